"""Hostile files and command lines: each is refused with one line, exit 2 and
no traceback, within 5 s (an alias bomb once took 40 s and gigabytes)."""
import subprocess
import sys
import time

import pytest

from ros_harness import ROOT

BOMB = ('a: &a ["x","x","x","x","x","x","x","x","x"]\n'
        + ''.join(f'{c}: &{c} [*{p},*{p},*{p},*{p},*{p},*{p},*{p},*{p},*{p}]\n'
                  for p, c in zip('abcdefgh', 'bcdefghi')))
LINE = 'speed_mps: 0.5\npath:\n  - line: {length_m: 1}\n'
FILES = {
    'bomb.yaml': BOMB,
    'huge.yaml': LINE + 'description: "' + 'x' * (2 * 1024 * 1024) + '"\n',
    'long.yaml': LINE + 'duration_s: 1.0e+9\n',
    'long_e.yaml': LINE + 'duration_s: 1e9\n',
    'nan.yaml': LINE + 'duration_s: .nan\n',
    'far.yaml': 'speed_mps: 0.001\npath:\n  - line: {length_m: 9000}\n',
    'binary.yaml': None,
    'params.yaml': '/**:\n  ros__parameters:\n    a: [1, 2\n',
}
CASES = [
    (['sim', '{bomb.yaml}'], 'aliases are not allowed'),
    (['sim', '{huge.yaml}'], 'larger than'),
    (['sim', '{long.yaml}'], 'duration_s: must be <= 3600'),
    (['sim', '{long_e.yaml}'], 'duration_s: must be <= 3600'),
    (['sim', '{nan.yaml}'], 'duration_s: expected a finite number'),
    (['sim', '{far.yaml}'], 'the reference lasts'),
    (['sim', '{binary.yaml}'], 'not text'),
    (['sim', 's_curve', '--set', 'scenario.duration_s=1e9'], 'must be <= 3600'),
    (['sim', 's_curve', '--set', 'scenario.speed_mps=nan'], "speed_mps: expected a number, got 'nan'"),
    (['sim', 's_curve', '--set', 'scenario.speed_mps=.nan'], 'speed_mps: expected a finite number'),
    (['sim', 's_curve', '--set', 'sample_time_s=0.0003'], 'must divide'),
    (['sim', 's_curve', '--set', 'scenario=3'], 'name a scenario key'),
    (['sim', 's_curve', '--set', 'steering.lookahead_m=[1, 2]'], 'expected a number'),
    (['sim', 's_curve', '--set', 'plant.payload_kg=1e308'], 'payload_kg: must be <= 100000'),
    (['launch', 's_curve', '--duration', 'nan'], '--duration: must be in (0, 3600]'),
    (['launch', 's_curve', '--duration', '0'], '--duration: must be in (0, 3600]'),
    (['launch', 's_curve', '--duration', '-3'], '--duration: must be in (0, 3600]'),
    (['launch', 's_curve', '--rate', '1e9'], 'real_time_factor: must be <= 100'),
    (['launch', 's_curve', '--namespace', '1robot'], '--namespace'),
    (['launch', 's_curve', '--params', '{params.yaml}'], 'malformed YAML'),
    (['launch', 's_curve', '--params', '{bomb.yaml}'], 'aliases are not allowed'),
    (['play', '/nonexistent', '--rate', '0'], '--rate: must be in [0.01, 100]'),
    (['play', '/nonexistent'], 'no such bag'),
]


@pytest.fixture(scope='module')
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp('hostile')
    for name, text in FILES.items():
        (d / name).write_bytes(bytes(range(256)) * 4 if text is None else text.encode())
    return d


@pytest.mark.parametrize('args, match', CASES, ids=[' '.join(a) for a, _ in CASES])
def test_hostile_input_is_one_line_exit_2_within_5_s(files, args, match):
    argv = list(args)
    for name in FILES:
        argv = [a.replace('{' + name + '}', str(files / name)) for a in argv]
    t0 = time.monotonic()
    out = subprocess.run([sys.executable, '-m', 'hfuzzy_nav.cli', *argv], capture_output=True,
                         text=True, cwd=ROOT, timeout=30)
    elapsed = time.monotonic() - t0
    lines = out.stderr.strip().splitlines()
    assert out.returncode == 2 and 'Traceback' not in out.stderr, out.stderr[-2000:]
    assert len(lines) == 1 and match in lines[0], out.stderr[-2000:]
    assert elapsed < 5.0, f'{elapsed:.1f} s'


def test_a_node_given_a_malformed_params_file_says_so_in_one_line(files):
    from ros_harness import NodeProc
    proc = NodeProc('hfuzzy_nav.ros.odometry', params_files=[files / 'params.yaml'],
                    log_dir=files)
    try:
        code = proc.wait(30)
    finally:
        proc.stop()
    out = proc.output().strip().splitlines()
    assert code == 2 and len(out) == 1 and 'malformed YAML' in out[0], out
