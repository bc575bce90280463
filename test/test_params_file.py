"""config/hfuzzy_nav.params.yaml holds only keys its nodes declare, with
values their schemas accept that differ from the schemas' defaults, each with
its reason, and none of the keys a launcher sets per run."""
import pytest
import yaml

from hfuzzy_nav.core.scenarios import load_scenario
from hfuzzy_nav.ros import graph
from ros_harness import ROOT

TEXT = (ROOT / 'config' / 'hfuzzy_nav.params.yaml').read_text()
SECTIONS = yaml.safe_load(TEXT)


def params_of(section):
    """The parameters a section may set: its node's, or (/**) every node's."""
    name = section.rsplit('/', 1)[-1]
    entries = graph.NODES if name in ('**', '*') else (graph.node(name),)
    return {p.name: p for entry in entries for p in entry.schema.params}


@pytest.mark.parametrize('section', sorted(SECTIONS))
def test_every_key_is_declared_by_its_node_and_valid(section):
    known = params_of(section)
    for key, value in SECTIONS[section]['ros__parameters'].items():
        param = known.get(key)
        assert param is not None, f'{section}: {key} is not a parameter of its node'
        param.check(value, section, key)


def test_the_shipped_file_keeps_the_schemas_cautious_limits():
    """Nothing in it raises a speed or acceleration limit: it is the file a user
    copies onto a robot (the scenario runs get the paper's limits from the launchers)."""
    for section, body in SECTIONS.items():
        for key in body['ros__parameters']:
            assert not key.startswith(('max_', 'cruise_')), (section, key)


def test_every_value_differs_from_the_schema_and_gives_its_reason():
    for section, body in SECTIONS.items():
        known = params_of(section)
        for key, value in body['ros__parameters'].items():
            default = known[key].default
            assert value != default, \
                f'{section}: {key}: {value!r} is the schema default: drop it'
            line = next(line for line in TEXT.splitlines() if line.strip().startswith(f'{key}:'))
            assert '#' in line.split(':', 1)[1], f'{section}: {key}: say why on its line (# ...)'


def test_no_key_fights_a_launcher_argument():
    planned = {(n.name, k) for n in graph.plan(graph.GraphArgs(record='bags/x'),
                                                load_scenario('s_curve')) for k in n.parameters}
    for section, body in SECTIONS.items():
        name = section.rsplit('/', 1)[-1]
        for key in body['ros__parameters']:
            assert (name, key) not in planned, (section, key)


def test_a_misspelt_node_section_is_refused_before_any_node_starts(tmp_path):
    from hfuzzy_nav.core.errors import ConfigError
    bad = {'/**/velocity_controler': {'ros__parameters': {'cmd_vel_timeout_s': 1.0}}}
    with pytest.raises(ConfigError, match=r'/\*\*/velocity_controler: names no node of the graph; '
                                          r'did you mean velocity_controller\?'):
        graph.check_params_file(bad, 'p.yaml')
    wrong_node = {'/**/odometry': {'ros__parameters': {'cmd_vel_timeout_s': 1.0}}}
    with pytest.raises(ConfigError, match=r'/\*\*/odometry.cmd_vel_timeout_s: not a parameter of '
                                          r'odometry'):
        graph.check_params_file(wrong_node, 'p.yaml')
    graph.check_params_file(SECTIONS, 'shipped')   # the shipped file passes


def test_the_launcher_refuses_a_bad_params_file_in_one_line(tmp_path):
    import subprocess
    import sys
    path = tmp_path / 'bad.params.yaml'
    path.write_text('/**/velocity_controler:\n  ros__parameters:\n    cmd_vel_timeout_s: 1.0\n')
    out = subprocess.run([sys.executable, '-m', 'hfuzzy_nav.cli', 'launch', 's_curve', '--params',
                          path], capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1, out.stderr
    assert 'did you mean velocity_controller?' in out.stderr


def test_scenario_plant_overrides_reach_the_plant_checked_and_typed(tmp_path):
    from hfuzzy_nav.core.errors import ConfigError
    scenario = tmp_path / 'heavy.yaml'
    scenario.write_text('speed_mps: 0.5\npath:\n  - line: {length_m: 2}\nplant: {payload_kg: 50}\n')
    nodes = {n.name: n for n in graph.plan(graph.GraphArgs(), load_scenario(scenario))}
    assert nodes['diff_drive_sim'].parameters['payload_kg'] == 50.0
    assert isinstance(nodes['diff_drive_sim'].parameters['payload_kg'], float)
    assert 'payload_kg' not in nodes['odometry'].parameters
    scenario.write_text('speed_mps: 0.5\npath:\n  - line: {length_m: 2}\nplant: {paylod_kg: 50}\n')
    with pytest.raises(ConfigError, match='paylod_kg: unknown key; did you mean payload_kg'):
        graph.plan(graph.GraphArgs(), load_scenario(scenario))
