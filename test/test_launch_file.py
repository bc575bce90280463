"""launch/sim.launch.py describes the same graph as `hfuzzy-nav launch`."""
import ast

from hfuzzy_nav.launcher import NODES
from ros_harness import ROOT


def launch_file_nodes():
    tree = ast.parse((ROOT / 'launch' / 'sim.launch.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and getattr(node.targets[0], 'id', None) == 'NODES':
            return ast.literal_eval(node.value)
    raise AssertionError('no NODES in launch/sim.launch.py')


def console_scripts():
    tree = ast.parse((ROOT / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for k, v in zip(node.keys, node.values):
                if isinstance(k, ast.Constant) and k.value == 'console_scripts':
                    return {s.split('=')[0].strip(): s.split('=')[1].strip()
                            for s in ast.literal_eval(v)}
    raise AssertionError('no console_scripts in setup.py')


def test_launch_file_starts_the_launchers_nodes_in_the_same_order():
    assert [name for name, _ in launch_file_nodes()] == [name for name, _ in NODES]


def test_only_the_plant_runs_on_wall_time():
    assert [name for name, sim in launch_file_nodes() if not sim] == ['diff_drive_sim']


def test_every_node_is_a_console_script_of_its_module():
    scripts = console_scripts()
    for name, module in NODES:
        assert scripts[name] == f'{module}:main'
