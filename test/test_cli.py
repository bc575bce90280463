"""`hfuzzy-nav sim` and `plant` from the command line: outputs, and one-line
errors with a non-zero exit on bad input."""
import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def cli(*args, cwd=None):
    return subprocess.run([sys.executable, '-m', 'hfuzzy_nav.cli', *map(str, args)],
                          capture_output=True, text=True, cwd=cwd or ROOT, timeout=120)


def test_sim_prints_metrics_and_writes_json_and_csv(tmp_path):
    out = cli('sim', 's_curve', '--controller', 'enhanced', '--json', tmp_path / 'm.json',
              '--csv', tmp_path / 'run.csv')
    assert out.returncode == 0, out.stderr
    assert 'max_position_error_m' in out.stdout
    metrics = json.loads((tmp_path / 'm.json').read_text())
    assert metrics['max_position_error_m'] < 0.05 and metrics['controller'] == 'enhanced'
    rows = list(csv.DictReader(open(tmp_path / 'run.csv')))
    assert len(rows) == 1601 and float(rows[-1]['t_s']) == pytest.approx(16.0)


def test_set_overrides_reach_controller_plant_and_scenario(tmp_path):
    base = cli('sim', 'circle', '--json', tmp_path / 'a.json')
    heavy = cli('sim', 'circle', '--set', 'plant.payload_kg=80', '--set', 'scenario.speed_mps=0.3',
                '--set', 'steering.lookahead_m=0.1', '--json', tmp_path / 'b.json')
    assert base.returncode == heavy.returncode == 0, heavy.stderr
    a = json.loads((tmp_path / 'a.json').read_text())
    b = json.loads((tmp_path / 'b.json').read_text())
    assert a['max_position_error_m'] != b['max_position_error_m']


def test_plant_open_loop_writes_the_trajectory(tmp_path):
    volts = tmp_path / 'v.csv'
    volts.write_text('t_s,left_V,right_V\n0,0,0\n1,6,6\n3,6,6\n')
    out = cli('plant', volts, '--csv', tmp_path / 'traj.csv', '--json', tmp_path / 'traj.json')
    assert out.returncode == 0, out.stderr
    rows = list(csv.DictReader(open(tmp_path / 'traj.csv')))
    assert list(rows[0]) == ['t_s', 'x_m', 'y_m', 'theta_rad', 'v_mps', 'w_radps',
                             'left_wheel_radps', 'right_wheel_radps', 'left_A', 'right_A']
    assert float(rows[-1]['t_s']) == pytest.approx(3.0) and float(rows[-1]['x_m']) > 0.5
    assert len(json.loads((tmp_path / 'traj.json').read_text())['x_m']) == len(rows)


def bad(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize('args, match', [
    (['sim', 'no_such_scenario'], 'no such built-in scenario'),
    (['sim', 's_curve', '--controller', 'fastest'], 'unknown controller'),
    (['sim', '/nonexistent/scenario.yaml'], 'not found'),
    (['sim', 's_curve', '--set', 'steering.lookahed_m=0.3'], 'unknown key'),
    (['sim', 's_curve', '--set', 'plant.payload_kg=heavy'], 'payload_kg: expected a number'),
    (['plant', '/nonexistent/v.csv'], 'not found'),
])
def test_bad_input_gives_one_line_and_nonzero_exit(args, match):
    out = cli(*args)
    assert out.returncode != 0
    assert 'Traceback' not in out.stderr
    assert match in out.stderr and len(out.stderr.strip().splitlines()) == 1, out.stderr


def test_malformed_files_give_one_line_errors(tmp_path):
    cases = [
        (['sim', bad(tmp_path, 'a.yaml', 'speed_mps: [1,\n')], 'malformed YAML'),
        (['sim', bad(tmp_path, 'b.yaml', 'mode: velocity\nv_mps: [[0, 0], [1, .nan]]\n'
                     'w_radps: [[0, 0], [1, 0]]\n')], 'finite'),
        (['sim', 's_curve', '--controller', bad(tmp_path, 'c.yaml', 'extends: paper.yaml\n'
                                                 'steering: {inference: max}\n')],
         'steering.inference: must be one of min, product'),
        (['plant', bad(tmp_path, 'v.csv', 't_s,left_V,right_V\n0,0,0\n1,nan,2\n')], 'NaN'),
        (['plant', bad(tmp_path, 'w.csv', 'time,l,r\n0,0,0\n')], 'header'),
    ]
    # The preset that extends paper.yaml must find it: copy it beside.
    (tmp_path / 'paper.yaml').write_text((ROOT / 'config/controllers/paper.yaml').read_text())
    for args, match in cases:
        out = cli(*args)
        assert out.returncode != 0 and 'Traceback' not in out.stderr, out.stderr
        assert match in out.stderr, out.stderr


def test_robot_overrides_reach_the_controllers_and_plant_overrides_only_the_plant(tmp_path):
    """--set robot.KEY changes the description both read; --set plant.KEY is a mismatch on purpose."""
    base = cli('sim', 's_curve', '--json', tmp_path / 'a.json')
    both = cli('sim', 's_curve', '--set', 'robot.wheel_radius_m=0.13', '--json', tmp_path / 'b.json')
    plant = cli('sim', 's_curve', '--set', 'plant.wheel_radius_m=0.13', '--json', tmp_path / 'c.json')
    assert base.returncode == both.returncode == plant.returncode == 0, plant.stderr
    a, b, c = (json.loads((tmp_path / f'{n}.json').read_text())['max_position_error_m'] for n in 'abc')
    assert len({a, b, c}) == 3
