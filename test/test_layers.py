"""Imports go one way: core <- sim_plant <- ros <- tools <- cli. Read with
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


def layer(module):
    if module == 'hfuzzy_nav.cli':
        return 5
    if module.startswith('hfuzzy_nav.tools'):
        return 4
    if module.startswith('hfuzzy_nav.ros'):
        return 3
    if module.startswith('sim_plant'):
        return 2
    if module.startswith('hfuzzy_nav.core'):
        return 1
    return 0   # hfuzzy_nav/__init__.py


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


def test_nothing_imports_the_cli():
    users = [m for m, path in ALL if m != 'hfuzzy_nav.cli' and any(
        n == 'hfuzzy_nav.cli' or n.startswith('hfuzzy_nav.cli.') for n in imports(path))]
    assert not users


def test_no_two_modules_share_a_name_and_none_shadows_the_standard_library():
    import sys
    leaves = {}
    for module, _ in ALL:
        leaf = module.rsplit('.', 1)[-1]
        if leaf in ('__init__', 'hfuzzy_nav', 'sim_plant', 'core', 'ros', 'tools'):
            continue
        assert leaf not in leaves, f'{module} and {leaves.get(leaf)}'
        assert leaf not in sys.stdlib_module_names, f'{module} is named after the standard library'
        leaves[leaf] = module


def test_the_layer_test_sees_a_violation():
    names = imports(None, 'import rclpy\ndef f():\n    from hfuzzy_nav.tools.bag import BagReader\n')
    assert 'rclpy' in names
    assert imported_layers(names) == {'hfuzzy_nav.tools.bag': 4, 'hfuzzy_nav.tools.bag.BagReader': 4}
    assert layer('hfuzzy_nav.core.fuzzy') < layer('sim_plant.dynamics') < layer('hfuzzy_nav.ros.graph')
