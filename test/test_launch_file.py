"""launch/sim.launch.py and `hfuzzy-nav launch` give every node the same
parameters and remaps: the launch file is loaded with small stand-ins for
`launch` and `launch_ros` (they do not install here) and compared with the
launcher's command lines for every built-in scenario and preset."""
import ast
import importlib.util
import sys
import types
from pathlib import Path

import pytest
import yaml

from hfuzzy_nav.core.presets import BUILTIN_PRESETS
from hfuzzy_nav.core.scenarios import builtin_scenarios, load_scenario
from hfuzzy_nav.ros import graph
from hfuzzy_nav.launching.launcher import Launch, command_line, write_run_params
from ros_harness import ROOT


class Recorded:
    """A stand-in action or substitution: keeps what it was made with."""

    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs


class LaunchConfiguration(Recorded):
    def perform(self, context):
        return context.launch_configurations[self.args[0]]


def stand_ins():
    mods = {name: types.ModuleType(name) for name in
            ('launch', 'launch.actions', 'launch.substitutions', 'launch_ros', 'launch_ros.actions')}
    mods['launch'].LaunchDescription = Recorded
    mods['launch.actions'].DeclareLaunchArgument = Recorded
    mods['launch.actions'].OpaqueFunction = Recorded
    mods['launch.substitutions'].LaunchConfiguration = LaunchConfiguration
    mods['launch_ros.actions'].Node = Recorded
    return mods


def load_launch_file(monkeypatch, filename):
    """(declared arguments {name: DeclareLaunchArgument kwargs}, nodes(**values))
    of launch/<filename>, loaded with the stand-ins; nodes() runs its
    OpaqueFunction with the declared defaults and `values`."""
    for name, module in stand_ins().items():
        monkeypatch.setitem(sys.modules, name, module)
    spec = importlib.util.spec_from_file_location(filename.split('.')[0] + '_launch',
                                                  ROOT / 'launch' / filename)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    description = module.generate_launch_description()
    arguments = {a.args[0]: a.kwargs for a in description.args[0]
                 if a.args and isinstance(a.args[0], str)}
    opaque = next(a for a in description.args[0] if 'function' in a.kwargs)
    defaults = {name: kw['default_value'] for name, kw in arguments.items() if 'default_value' in kw}

    def nodes(**values):
        context = types.SimpleNamespace(launch_configurations=dict(defaults, **values))
        return {n.kwargs['name']: n.kwargs for n in opaque.kwargs['function'](context)}
    return arguments, nodes


@pytest.fixture
def launch_file(monkeypatch):
    arguments, nodes = load_launch_file(monkeypatch, 'sim.launch.py')
    nodes.declared = {name: kw['default_value'] for name, kw in arguments.items()}
    return nodes


def launcher_nodes(scenario, controller, tmp_path, **kw):
    """{name: (namespace, params files, parameters, remaps)} from the launcher's command lines."""
    launch = Launch(scenario, controller=controller, log_dir=tmp_path, progress=lambda m: None, **kw)
    args = launch.graph_args(tmp_path / 'stats.json')
    launched = graph.plan(args, launch.scenario)
    run_params = write_run_params(tmp_path / 'run.params.yaml', launched)
    sections = yaml.safe_load(run_params.read_text())
    out = {}
    for n in launched:
        cmd = command_line(n, run_params)
        assert cmd[1:3] == ['-m', n.module]
        files = [cmd[i + 1] for i, a in enumerate(cmd) if a == '--params-file']
        assert files[-1] == str(run_params)
        remaps = [tuple(cmd[i + 1].split(':=')) for i, a in enumerate(cmd) if a == '-r']
        ns = dict(remaps).pop('__ns', '')
        out[n.name] = (ns, files[:-1], sections[f'/**/{n.name}']['ros__parameters'],
                       [r for r in remaps if r[0] != '__ns'])
    return out, args


def as_strings(args):
    return {k: str(v) for k, v in vars(args).items()}


@pytest.mark.parametrize('scenario', builtin_scenarios())
@pytest.mark.parametrize('controller', BUILTIN_PRESETS)
def test_every_node_gets_the_launchers_parameters_and_remaps(launch_file, tmp_path, scenario,
                                                               controller):
    ours, args = launcher_nodes(scenario, controller, tmp_path)
    theirs = launch_file(**as_strings(args))
    assert set(theirs) == set(ours)
    for name, (ns, files, params, remaps) in ours.items():
        node = theirs[name]
        assert node['executable'] == graph.node(name).executable
        assert node['namespace'] == ns
        assert node['parameters'] == [*files, params], name
        assert node['remappings'] == remaps, name


def test_namespace_and_recording_reach_both_launchers_alike(launch_file, tmp_path):
    ours, args = launcher_nodes('circle', 'enhanced', tmp_path, namespace='robot1',
                                record_dir=tmp_path / 'bag')
    theirs = launch_file(**as_strings(args))
    assert 'recorder' in ours and set(theirs) == set(ours)
    for name, (ns, files, params, remaps) in ours.items():
        assert ns == '/robot1' and remaps == [('/clock', '/robot1/clock'), ('/tf', '/robot1/tf'),
                                            ('/tf_static', '/robot1/tf_static')]
        assert theirs[name]['parameters'] == [*files, params]
        assert theirs[name]['remappings'] == remaps


def test_the_launch_files_own_defaults_follow_the_scenario_and_the_preset(launch_file):
    nodes = launch_file(scenario='velocity_profile', controller='enhanced')
    assert nodes['fuzzy_steering']['parameters'][-1]['mode'] == 'velocity'
    # odometry reads odometry.integration from the preset it is given (exact_arc in enhanced)
    for name in ('odometry', 'velocity_controller', 'fuzzy_steering'):
        assert nodes[name]['parameters'][-1]['controller'] == 'enhanced'
    assert nodes['diff_drive_sim']['parameters'][-1]['use_sim_time'] is False
    source = Path(load_scenario('velocity_profile').source).resolve()
    assert nodes['path_publisher']['parameters'][-1]['scenario'] == str(source)
    assert 'recorder' not in nodes
    assert set(launch_file.declared) == {f for f in vars(graph.GraphArgs())}


def console_scripts():
    tree = ast.parse((ROOT / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for k, v in zip(node.keys, node.values):
                if isinstance(k, ast.Constant) and k.value == 'console_scripts':
                    return {s.split('=')[0].strip(): s.split('=')[1].strip()
                            for s in ast.literal_eval(v)}
    raise AssertionError('no console_scripts in setup.py')


def test_every_node_is_a_console_script_of_its_module():
    scripts = console_scripts()
    for entry in graph.NODES:
        assert scripts[entry.executable] == f'{entry.module}:main'


def test_only_the_plant_runs_on_wall_time():
    assert [n.name for n in graph.NODES if not n.sim_time] == ['diff_drive_sim']


def test_a_robot_file_reaches_every_node_that_reads_the_robot(launch_file, tmp_path):
    """`launch --robot` (robot_file:=): an identified robot for the plant and the
    controllers alike; the scenario's plant overrides still come last."""
    robot = yaml.safe_load((ROOT / 'config' / 'robot.yaml').read_text())
    robot['wheel_radius_m'] = 0.13
    robot['left_motor']['armature_resistance_ohm'] = 0.6
    path = tmp_path / 'my_robot.yaml'
    path.write_text(yaml.safe_dump(robot))
    ours, args = launcher_nodes('s_curve', 'paper', tmp_path, robot_file=path)
    theirs = launch_file(**as_strings(args))
    for name, (_, files, params, _) in ours.items():
        assert theirs[name]['parameters'] == [*files, params], name
    assert ours['odometry'][2]['wheel_radius_m'] == 0.13
    assert ours['velocity_controller'][2]['wheel_radius_m'] == 0.13
    assert ours['diff_drive_sim'][2]['left_motor.armature_resistance_ohm'] == 0.6
    assert 'wheel_radius_m' not in ours['fuzzy_steering'][2]
    bad = tmp_path / 'bad.yaml'
    bad.write_text(yaml.safe_dump(dict(robot, wheel_radius_m=-1.0)))
    with pytest.raises(Exception, match='wheel_radius_m'):
        launcher_nodes('s_curve', 'paper', tmp_path, robot_file=bad)


@pytest.mark.parametrize('filename', ['sim.launch.py', 'robot.launch.py'])
def test_the_controller_argument_is_described_by_its_parameter(monkeypatch, filename):
    """One name, `controller`, whose description lists every preset file."""
    arguments, _ = load_launch_file(monkeypatch, filename)
    assert 'controller_preset' not in arguments
    assert arguments['controller']['description'] == graph.CONTROLLER.description
    words = set(graph.CONTROLLER.description.replace(',', ' ').split())
    assert {path.stem for path in (ROOT / 'config' / 'controllers').glob('*.yaml')} <= words
