"""Each of the paper's formulas is written once, as a plain function marked
`@formula`: numbers in, numbers out, sequences indexed by position, only the
math functions numba also knows. Plain Python runs it as written (the nodes,
the in-process simulator); hfuzzy_nav/sim/compiled.py compiles the very same
source with numba for the batch simulator. Nothing here imports numba.

Rules a formula keeps, so that both runs give the same numbers:
- it calls only other formulas, `math` functions and built-ins numba compiles,
  and `hypot` below for math.hypot (the one the two runs compute differently);
- sequences are indexed (`a[i]`), never sliced or appended: Python passes
  lists, the compiled batch passes numpy rows;
- results are returned as a number or a tuple, or written into a sequence the
  caller owns (`out[0] = ...`).
"""
import math

FORMULAS = {}     # 'module.name' -> the plain function
CALLED = set()    # formulas the compiled code calls rather than inlines
_COMPILED = {}    # plain function -> its compiled twin, once a tool has compiled them


def formula(fn=None, *, inline=True):
    """Mark fn as a formula (returned unchanged). `@formula(inline=False)` is
    for a whole step that the batch loop calls once per step (a controller, the
    plant): compiled as a function of its own and called, where the small
    formulas are inlined into their callers. numba's inliner copies a callee's
    IR once per block of it, so inlining the big steps as well doubles the
    compile time (measured: 41 s against 19 s) for no measured gain per step."""
    def mark(fn):
        FORMULAS[f'{fn.__module__}.{fn.__qualname__}'] = fn
        if not inline:
            CALLED.add(fn)
        return fn
    return mark if fn is None else mark(fn)


@formula
def hypot(x, y):
    """sqrt(x^2 + y^2), as formulas take it: math.hypot is CPython's own algorithm
    and numba's is the C library's, and the two differ in the last bit for about
    1 input in 200; a square root is exact in both. For the bounded errors the
    formulas see (|x|, |y| < 1e150), without overflow."""
    return math.sqrt(x * x + y * y)


def fastest(fn):
    """fn's compiled twin where a tool has compiled the formulas
    (hfuzzy_nav.sim.compiled.compile_formulas), else fn itself: for callers
    that hand a formula whole arrays (the metrics), not one control step."""
    return _COMPILED.get(fn, fn)


def register_compiled(twins):
    """{plain function: compiled twin}, from hfuzzy_nav.sim.compiled."""
    _COMPILED.update(twins)
