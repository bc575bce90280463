"""The package builds with colcon (from PyPI) in a fresh workspace, every
node's executable lands where `ros2 run` looks, and each one starts."""
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hfuzzy_nav.ros.graph import NODES
from ros_harness import ROOT

COLCON = Path(sys.executable).parent / 'colcon'


def project_files():
    out = subprocess.run(['git', 'ls-files', '--cached', '--others', '--exclude-standard'],
                         cwd=ROOT, capture_output=True, text=True, check=True)
    return [f for f in out.stdout.splitlines() if (ROOT / f).is_file()]


@pytest.fixture(scope='module')
def workspace(tmp_path_factory):
    if not COLCON.exists():
        pytest.fail(f'colcon is not installed in {COLCON.parent} (requirements-test.txt)')
    ws = tmp_path_factory.mktemp('ws')
    src = ws / 'src' / 'hfuzzy_nav'
    for f in project_files():
        (src / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / f, src / f)
    env = dict(os.environ, AMENT_PREFIX_PATH=str(Path(sys.executable).parent.parent))
    build = subprocess.run([str(COLCON), 'build'], cwd=ws, env=env, capture_output=True,
                           text=True, timeout=300)
    assert build.returncode == 0, build.stdout + build.stderr
    return ws


def test_every_node_executable_is_installed_where_ros2_run_looks(workspace):
    lib = workspace / 'install' / 'hfuzzy_nav' / 'lib' / 'hfuzzy_nav'
    for entry in NODES:
        exe = lib / entry.executable
        assert exe.is_file() and os.access(exe, os.X_OK), entry.name
    share = workspace / 'install' / 'hfuzzy_nav' / 'share' / 'hfuzzy_nav'
    assert (share / 'package.xml').is_file() and (share / 'launch' / 'sim.launch.py').is_file()
    assert (share / 'config' / 'rules' / 'paper_rules.yaml').is_file()
    assert (workspace / 'install' / 'hfuzzy_nav' / 'share' / 'ament_index' / 'resource_index'
            / 'packages' / 'hfuzzy_nav').is_file()


def test_every_installed_node_starts_and_stops_cleanly(workspace, tmp_path):
    install = workspace / 'install' / 'hfuzzy_nav'
    site = next((install / 'lib').glob('python3*/site-packages'))
    env = dict(os.environ, PYTHONPATH=str(site),
               AMENT_PREFIX_PATH=f'{install}:{Path(sys.executable).parent.parent}')
    procs, logs = {}, {}
    try:
        for name in (entry.executable for entry in NODES):
            # Output to a file: a pipe nobody reads fills up and blocks the node's exit.
            logs[name] = tmp_path / f'{name}.log'
            with open(logs[name], 'wb') as log:
                procs[name] = subprocess.Popen([str(install / 'lib' / 'hfuzzy_nav' / name),
                                                '--ros-args', '-r', '__ns:=/colcon_test'],
                                               env=env, cwd=workspace, stdout=log,
                                               stderr=subprocess.STDOUT)
        time.sleep(5.0)
        for name, p in procs.items():
            assert p.poll() is None, f'{name} exited: {logs[name].read_text(errors="replace")}'
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        codes = {}
        for name, p in procs.items():
            try:
                codes[name] = p.wait(15)
            except subprocess.TimeoutExpired:
                p.kill()
                codes[name] = f'still running 15 s after SIGINT (killed): ' \
                              f'{logs[name].read_text(errors="replace")[-2000:]}'
    # The installed copy found its config through the ament index (the path publisher
    # loads config/scenarios/s_curve.yaml) and every node shut down cleanly.
    assert codes == {name: 0 for name in procs}, codes
