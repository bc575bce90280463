"""The two tiers (test/README.md) stay true: the lists in conftest.py name
modules and tests that exist, every module listed as starting processes starts
one in every test, and the fast tier's guard refuses every way to start one."""
import ast
import multiprocessing
import os
import subprocess
import sys

import pytest

from conftest import GUARD, LONG_MODULES, PROCESS_MODULES, ROOT, SLOW, TIMED_GRAPH_MODULES

TEST = ROOT / 'test'


def _tests_of(module):
    tree = ast.parse((TEST / module).read_text(encoding='utf-8'))
    names = set()
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            names.add(node.name)
        elif isinstance(node, ast.ClassDef):
            names.update(f'{node.name}::{f.name}' for f in node.body if isinstance(f, ast.FunctionDef))
    return names


def test_the_lists_name_modules_and_tests_that_exist():
    missing = sorted(m for m in PROCESS_MODULES if not (TEST / m).is_file())
    assert not missing, f'PROCESS_MODULES in test/conftest.py lists modules that are gone: {missing}'
    for key, reason in SLOW.items():
        module, _, test = key.partition('::')
        assert (TEST / module).is_file(), f'SLOW in test/conftest.py: no module {module}'
        assert not test or test.split('[', 1)[0] in _tests_of(module), \
            f'SLOW in test/conftest.py: {module} has no test {test}'
        assert reason.strip(), f'SLOW in test/conftest.py: {key} needs its measured reason'
    assert not {k.partition('::')[0] for k in SLOW} & PROCESS_MODULES
    for name, listed in (('TIMED_GRAPH_MODULES', TIMED_GRAPH_MODULES), ('LONG_MODULES', LONG_MODULES)):
        missing = sorted(m for m in listed if not (TEST / m).is_file())
        assert not missing, f'{name} in test/conftest.py lists modules that are gone: {missing}'
    assert not set(LONG_MODULES) & TIMED_GRAPH_MODULES


def test_every_listed_module_starts_a_process_in_every_test():
    """The fast tier itself fails when a module not listed has only tests that
    start a process; this is the other way round (it starts pytest: full tier)."""
    out = subprocess.run(
        [sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider', '--fast', '--fast-audit',
         *sorted(f'test/{m}' for m in PROCESS_MODULES), 'test/test_test_tiers.py'],
        cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0 and 'tiers:' not in out.stdout, out.stdout[-4000:] + out.stderr


def test_the_fast_tier_refuses_every_way_to_start_a_process_or_dds(request):
    tiers = request.config.pluginmanager.get_plugin('hfuzzy_tiers')
    if tiers is None:
        pytest.skip('checks the --fast guard (test_every_listed_module_starts_a_process_in_every_test '
                    'runs it so)')
    import rclpy
    import rclpy.context
    attempts = {
        'subprocess': lambda: subprocess.run(['true']),
        'multiprocessing': lambda: multiprocessing.get_context('spawn').Process(target=int).start(),
        'rclpy.init': rclpy.init,
        'Context.init': lambda: rclpy.context.Context().init(),
    }
    for name in ('fork', 'forkpty', 'posix_spawn', 'posix_spawnp', 'system'):
        if hasattr(os, name):
            # called only once it is known to be the guard's: an os.fork here would fork pytest
            assert hasattr(getattr(os, name), 'guarded'), f'os.{name} is not guarded'
            attempts[f'os.{name}'] = lambda f=getattr(os, name): f('true', ['true'], {})
    try:
        for what, attempt in attempts.items():
            with pytest.raises(pytest.skip.Exception, match=GUARD) as refused:
                attempt()
            assert refused.value.allow_module_level, what  # at import time, the module is skipped
    finally:
        tiers.hit = None  # the refusals above were this test's own
