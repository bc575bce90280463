"""Each of the paper's formulas is written once, as a plain function marked
`@formula`: numbers in, numbers out, sequences indexed by position, only the
math functions numba also knows. Plain Python runs it as written (the nodes,
the in-process simulator); hfuzzy_nav/sim/compiled.py compiles the very same
source with numba for the batch simulator. Nothing here imports numba.

Rules a formula keeps, so that both runs give the same numbers:
- it calls only other formulas, `math` functions and built-ins numba compiles;
- sequences are indexed (`a[i]`), never sliced or appended: Python passes
  lists, the compiled batch passes numpy rows;
- results are returned as a number or a tuple, or written into a sequence the
  caller owns (`out[0] = ...`).
"""
FORMULAS = {}     # 'module.name' -> the plain function
_COMPILED = {}    # plain function -> its compiled twin, once a tool has compiled them


def formula(fn):
    """Mark fn as a formula (returned unchanged)."""
    FORMULAS[f'{fn.__module__}.{fn.__qualname__}'] = fn
    return fn


def fastest(fn):
    """fn's compiled twin where a tool has compiled the formulas
    (hfuzzy_nav.sim.compiled.compile_formulas), else fn itself: for callers
    that hand a formula whole arrays (the metrics), not one control step."""
    return _COMPILED.get(fn, fn)


def register_compiled(twins):
    """{plain function: compiled twin}, from hfuzzy_nav.sim.compiled."""
    _COMPILED.update(twins)
