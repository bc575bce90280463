"""Imports go one way: core <- sim_plant, bags <- ros <- the user's tools <- cli. Read with
ast from every module of the package (no import needed)."""
import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
# (core.config may ask ament_index_python where an installed package's share is:
# a path lookup, not ROS communication.)
ROS_PACKAGES = ('rclpy', 'rcl_interfaces', 'builtin_interfaces', 'geometry_msgs', 'nav_msgs',
                'sensor_msgs', 'std_msgs', 'rosgraph_msgs', 'launch', 'launch_ros')


def modules():
    for package in ('hfuzzy_nav', 'sim_plant'):
        for path in sorted((ROOT / package).rglob('*.py')):
            name = '.'.join(path.relative_to(ROOT).with_suffix('').parts)
            yield name.removesuffix('.__init__'), path


def imports(path, source=None):
    out = set()
    for node in ast.walk(ast.parse(source if source is not None else path.read_text())):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                raise AssertionError(f'{path}: relative import; write the layer out in full')
            out.add(node.module)
            out.update(f'{node.module}.{a.name}' for a in node.names)
    return out


# Each folder of the package and its layer; a module may import only from its
# own layer or a lower one.
LAYERS = {
    'hfuzzy_nav.core': 1,           # the controller of Fig. 2, the robot description
    'sim_plant': 2,                 # the simulated robot
    'hfuzzy_nav.bags': 2,           # the bag file format
    'hfuzzy_nav.ros': 3,            # nodes and their helpers
    'hfuzzy_nav.sim': 4,            # what a user runs: the simulators,
    'hfuzzy_nav.studies': 4,        # benchmarks and tuning,
    'hfuzzy_nav.sysid': 4,          # excitation and identification,
    'hfuzzy_nav.launching': 4,      # the launcher,
    'hfuzzy_nav.reports': 4,        # analysis, plots and tables
    'hfuzzy_nav.cli': 5,
}


def layer(module):
    for prefix, level in LAYERS.items():
        if module == prefix or module.startswith(prefix + '.'):
            return level
    if module == 'hfuzzy_nav':
        return 0
    raise AssertionError(f'{module}: in no layer; add its folder to LAYERS')


def imported_layers(names):
    return {n: layer(n) for n in names if n.startswith(('hfuzzy_nav.', 'sim_plant'))}


ALL = list(modules())


@pytest.mark.parametrize('module, path', ALL, ids=[m for m, _ in ALL])
def test_no_module_imports_a_higher_layer(module, path):
    mine = layer(module)
    higher = {n: lv for n, lv in imported_layers(imports(path)).items() if lv > mine}
    assert not higher, f'{module} (layer {mine}) imports {higher}'


@pytest.mark.parametrize('module, path', ALL, ids=[m for m, _ in ALL])
def test_core_and_the_plant_import_no_ros(module, path):
    if layer(module) > 2:
        return
    ros = sorted(n for n in imports(path) if n.split('.')[0] in ROS_PACKAGES)
    assert not ros, f'{module} imports {ros}'


def in_cli(module):
    return module == 'hfuzzy_nav.cli' or module.startswith('hfuzzy_nav.cli.')


def test_nothing_imports_the_cli():
    users = [m for m, path in ALL if not in_cli(m) and any(
        n == 'hfuzzy_nav.cli' or n.startswith('hfuzzy_nav.cli.') for n in imports(path))]
    assert not users


def test_no_two_modules_share_a_name_and_none_shadows_the_standard_library():
    """Leaf names are unique, except that the modules of hfuzzy_nav.cli are named
    after their commands, as ros2cli's verbs are (cli/identify.py runs
    sysid/identify.py)."""
    import sys
    leaves = {}
    for module, _ in ALL:
        leaf = module.rsplit('.', 1)[-1]
        if module in LAYERS or module == 'hfuzzy_nav':
            continue
        assert leaf not in sys.stdlib_module_names, f'{module} is named after the standard library'
        if not in_cli(module):
            assert leaf not in leaves, f'{module} and {leaves.get(leaf)}'
            leaves[leaf] = module


def test_the_layer_test_sees_a_violation():
    names = imports(None, 'import rclpy\ndef f():\n    from hfuzzy_nav.studies.bench import main\n')
    assert 'rclpy' in names
    assert imported_layers(names) == {'hfuzzy_nav.studies.bench': 4, 'hfuzzy_nav.studies.bench.main': 4}
    assert layer('hfuzzy_nav.core.fuzzy') < layer('sim_plant.dynamics') < layer('hfuzzy_nav.ros.graph')


def test_nodes_live_only_in_ros():
    """A class built on an rclpy node (directly or through the base in ros/common.py)
    anywhere but hfuzzy_nav/ros/ is a node hidden among the tools."""
    bases = ('Node', 'HfuzzyNode', 'GuardedNode', 'LifecycleNode')
    hidden = []
    for module, path in ALL:
        if layer(module) == 3:
            continue
        for cls in ast.walk(ast.parse(path.read_text())):
            if isinstance(cls, ast.ClassDef):
                names = {b.id if isinstance(b, ast.Name) else getattr(b, 'attr', '') for b in cls.bases}
                if names & set(bases):
                    hidden.append(f'{module}.{cls.name}')
    assert not hidden, f'nodes outside hfuzzy_nav/ros/: {hidden}'
