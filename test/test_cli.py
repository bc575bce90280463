"""`hfuzzy-nav sim` and `plant` from the command line: outputs, and one-line
errors with a non-zero exit on bad input. The parser: one module per command,
one name for the controller preset (`--controller`), help texts from one place
(the preset files, the schema's descriptions), and a fast `--help`."""
import argparse
import ast
import csv
import json
import re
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


# ---------------------------------------------------------------- the parser, one module per command

PRESET_FILES = sorted(p.stem for p in (ROOT / 'config' / 'controllers').glob('*.yaml'))
# Options (and positionals) that set a node parameter: (command, flag or dest) -> (node, parameter).
SCHEMA_BACKED = {
    ('sim', 'scenario'): ('path_publisher', 'scenario'),
    ('launch', 'scenario'): ('path_publisher', 'scenario'),
    ('launch', '--rate'): ('diff_drive_sim', 'real_time_factor'),
    ('excite', '--profile'): ('excitation', 'profile'),
    ('excite', '--amplitude-V'): ('excitation', 'amplitude_V'),
    ('excite', '--duration'): ('excitation', 'duration_s'),
}
WITH_CONTROLLER = {'sim', 'launch', 'surface', 'tune', 'bench sensitivity'}


def parsers(parser=None, path=()):
    """(command path, parser) of the parser and every sub-parser under it."""
    from hfuzzy_nav.cli import build_parser
    parser = parser or build_parser()
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from parsers(sub, path + (name,))


def options():
    """(command, option name: its first flag or its dest, action) of every command."""
    for path, parser in parsers():
        for action in parser._actions:
            if not isinstance(action, (argparse._SubParsersAction, argparse._HelpAction)):
                yield ' '.join(path), (action.option_strings or [action.dest])[0], action


def flat_help(parser):
    return ' '.join(parser.format_help().split())


def test_the_preset_files_are_the_built_in_presets():
    from hfuzzy_nav.core.presets import BUILTIN_PRESETS
    assert 'paper_fitted' in PRESET_FILES and set(PRESET_FILES) == set(BUILTIN_PRESETS)


def test_every_controller_option_names_every_preset_file():
    from hfuzzy_nav.ros import graph
    found = {command: action for command, flag, action in options() if flag == '--controller'}
    assert set(found) == WITH_CONTROLLER
    screens = dict((' '.join(path), flat_help(p)) for path, p in parsers())
    for command, action in found.items():
        assert action.help == graph.CONTROLLER.description and action.default == 'paper', command
        for name in PRESET_FILES:
            assert re.search(rf'\b{name}\b', action.help), (command, name)
            assert re.search(rf'\b{name}\b', screens[command]), (command, name)


def test_one_name_for_the_preset_option():
    flags = {f for _, _, action in options() for f in action.option_strings}
    assert not flags & {'--preset', '--config'}
    assert parsed('tune', '--controller', 'enhanced').controller == 'enhanced'
    with pytest.raises(SystemExit):
        parsed('tune', '--preset', 'enhanced')


def parsed(*argv):
    from hfuzzy_nav.cli import build_parser
    return build_parser().parse_args(list(argv))


def test_options_that_set_a_parameter_take_its_schema_description():
    from hfuzzy_nav.ros import graph
    actions = {(command, flag): action for command, flag, action in options()}
    for (command, flag), (node, name) in SCHEMA_BACKED.items():
        param = graph.node(node).schema.by_name[name]
        assert actions[command, flag].help == param.description, (command, flag)
        assert actions[command, flag].parameter is param
    backed = {key for key, action in actions.items() if getattr(action, 'parameter', None)}
    assert backed == set(SCHEMA_BACKED) | {(c, '--controller') for c in WITH_CONTROLLER}
    assert actions['excite', '--profile'].choices == graph.node('excitation').schema.by_name['profile'].choices


def test_the_help_screens_add_the_schema_default_and_range():
    screens = dict((' '.join(path), flat_help(p)) for path, p in parsers())
    assert "(and no more than supply_voltage_V) (default: the node's, 3 V; range (0, 24])" in screens['excite']
    assert "(default: the node's, steps)" in screens['excite']
    assert 'per wall second (with publish_clock) (default 1; range [0.05, 100])' in screens['launch']
    assert 'a path to a preset .yaml (default paper)' in screens['tune']


def test_every_command_is_a_module_with_its_arguments_and_run():
    from hfuzzy_nav import cli
    from hfuzzy_nav.cli import bench
    for path, parser in parsers():
        table = {(): cli.VERBS, ('bench',): bench.SUBCOMMANDS}.get(path)
        if table is None:
            continue
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        assert list(sub.choices) == list(table), path
        for name, module in table.items():
            assert module.__name__.rsplit('.', 1)[-1] == name
            assert module.HELP and callable(module.add_arguments) and callable(module.run)


def test_bench_tuned_names_the_controllers_it_tunes():
    from hfuzzy_nav.cli.bench import tuned
    from hfuzzy_nav.studies.tuned_comparison import CONTROLLERS
    assert all(re.search(rf'\b{c}\b', tuned.HELP) for c in CONTROLLERS)


def test_the_help_imports_nothing_heavy():
    code = ('import sys\nfrom test_cli import parsers\n'
            'for _, p in parsers(): p.format_help()\n'
            "print(sorted(m for m in ('numpy', 'numba', 'scipy', 'rclpy', 'matplotlib') if m in sys.modules))")
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         cwd=ROOT / 'test', timeout=60)
    assert out.returncode == 0 and out.stdout.strip() == '[]', out.stdout + out.stderr
    top = cli('--help')
    assert top.returncode == 0 and all(f' {v} ' in top.stdout for v in ('sim', 'bench', 'identify'))


def test_setup_installs_every_package_of_the_tree():
    tree = ast.parse((ROOT / 'setup.py').read_text())
    subpackages = next(ast.literal_eval(n.value) for n in tree.body if isinstance(n, ast.Assign)
                       and getattr(n.targets[0], 'id', None) == 'SUBPACKAGES')
    on_disk = {'.'.join(p.parent.relative_to(ROOT / 'hfuzzy_nav').parts)
               for p in (ROOT / 'hfuzzy_nav').rglob('__init__.py')} - {''}
    assert set(subpackages) == on_disk


@pytest.mark.parametrize('value', ['-1', 'abc', '233', '1.5'])
def test_a_bad_ros_domain_id_is_one_line_for_the_dds_commands_and_the_nodes(value, monkeypatch,
                                                                           capsys):
    from hfuzzy_nav.cli import main
    from hfuzzy_nav.ros.common import run
    from hfuzzy_nav.ros.odometry import OdometryNode
    monkeypatch.setenv('ROS_DOMAIN_ID', value)
    assert main(['play', 'no_such_bag']) == 2
    assert run(OdometryNode, ['odometry']) == 2
    err = capsys.readouterr().err.splitlines()
    want = f"ROS_DOMAIN_ID='{value}': must be an integer from 0 to 232"
    assert err == [f'hfuzzy-nav: error: {want}', f'[odometry] error: {want}']


def test_valid_ros_domain_ids():
    from hfuzzy_nav.ros.graph import domain_id_problem
    assert all(domain_id_problem(env) is None for env in
               ({}, {'ROS_DOMAIN_ID': ''}, {'ROS_DOMAIN_ID': '0'}, {'ROS_DOMAIN_ID': '232'}))


def test_the_console_script_is_where_the_readme_calls_it():
    # .venv/bin/hfuzzy-nav: an editable install by `setup.py develop` would put it
    # where setup.cfg tells colcon instead (lib/hfuzzy_nav); scripts/setup-venv uses PEP 517.
    script = Path(sys.executable).parent / 'hfuzzy-nav'
    assert script.is_file(), f'{script} is missing: scripts/setup-venv should install it'
    out = subprocess.run([str(script), '--help'], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and 'launch' in out.stdout, out.stderr
