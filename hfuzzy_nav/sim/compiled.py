"""The formulas of core/ and sim_plant/ (every function marked @formula),
compiled by numba from their own source for the batch simulator.

Each formula is cloned with a copy of its module's globals in which every
formula it calls is the compiled twin, then handed to numba.njit: the same
code, in machine code. Formulas are inlined into their callers, but for the
whole steps marked `@formula(inline=False)` (core/formula.py). No fastmath (IEEE operations one for one, so a lane
equals the plain run); error_model 'numpy' (a division by zero gives inf or
NaN, not an exception). The machine code is cached on disk in a directory
named by a hash of the formulas' source files and numba's version, so an
edited formula is never served from a stale cache.
"""
import functools
import hashlib
import importlib
import os
import sys
import types
from pathlib import Path

from hfuzzy_nav.core import formula as registry

# Every module that defines formulas; compile_formulas imports them all.
FORMULA_MODULES = (
    'hfuzzy_nav.core.formula', 'hfuzzy_nav.core.fuzzy', 'hfuzzy_nav.core.dead_reckoning',
    'hfuzzy_nav.core.steering', 'hfuzzy_nav.core.velocity_control', 'hfuzzy_nav.core.baselines',
    'hfuzzy_nav.core.nearest', 'hfuzzy_nav.core.metrics', 'sim_plant.dynamics',
    'sim_plant.encoders', 'hfuzzy_nav.sim.batch_lanes',
)


def cache_dir():
    """Where the compiled code is kept: $HFUZZY_NAV_CACHE or ~/.cache/hfuzzy_nav,
    then numba-<hash of the formula modules' source, this module's (the compile
    options) and numba's version>."""
    import numba
    digest = hashlib.sha256(numba.__version__.encode())
    digest.update(Path(__file__).read_bytes())      # the compile options live here
    for name in FORMULA_MODULES:
        digest.update(Path(sys.modules[name].__file__).read_bytes())
    base = os.environ.get('HFUZZY_NAV_CACHE') or os.path.join(
        os.environ.get('XDG_CACHE_HOME') or os.path.expanduser('~/.cache'), 'hfuzzy_nav')
    return os.path.join(base, f'numba-{digest.hexdigest()[:16]}')


def _writable(path):
    try:
        os.makedirs(path, exist_ok=True)
        probe = os.path.join(path, f'.probe-{os.getpid()}')
        with open(probe, 'w'):
            pass
        os.remove(probe)
        return True
    except OSError:
        return False


@functools.cache
def compile_formulas():
    """{plain formula: compiled twin} of every formula, registered with
    core.formula (so `fastest` finds them). Compiled lazily by numba: each twin
    on its first call, from the disk cache when it is there."""
    import numba
    for name in FORMULA_MODULES:
        importlib.import_module(name)
    directory = cache_dir()
    cache = _writable(directory)
    if cache:
        numba.config.CACHE_DIR = directory
    plain = list(registry.FORMULAS.values())
    namespaces = {}
    for fn in plain:
        namespaces.setdefault(fn.__module__, dict(fn.__globals__))
    twins = {}
    for fn in plain:
        clone = types.FunctionType(fn.__code__, namespaces[fn.__module__], fn.__name__,
                                   fn.__defaults__, fn.__closure__)
        clone.__qualname__, clone.__module__ = fn.__qualname__, fn.__module__
        twins[fn] = numba.njit(cache=cache, error_model='numpy', nogil=True, _nrt=False,
                               inline='never' if fn in registry.CALLED else 'always')(clone)
    for ns in namespaces.values():
        for key, value in ns.items():
            if isinstance(value, types.FunctionType) and value in twins:
                ns[key] = twins[value]
    registry.register_compiled(twins)
    return twins


def compiled(fn):
    """The compiled twin of the formula fn."""
    return compile_formulas()[fn]
