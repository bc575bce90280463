"""Fuzzy engine of the paper's section 3: triangular terms (eq 29),
two-input rule tables, min or product inference and the centre-average
defuzzifier (eq 20).

The formulas (eqs 29 and 20) are plain functions that the batch simulator
compiles (core/formula.py); TermSet and FuzzySystem validate a system and
hold its numbers in the form the formulas read.
"""
import math

import numpy as np

from hfuzzy_nav.core.config import finite_number as _finite
from hfuzzy_nav.core.errors import ConfigError
from hfuzzy_nav.core.formula import fastest, formula

INFERENCE_METHODS = ('min', 'product')


class TermSet:
    """Ordered triangular terms over a bounded universe of one input.

    The first term is a left shoulder (membership 1 below its vertex) and the
    last a right shoulder (1 above its vertex), as in the paper's Figs 3-4.
    Inputs outside the universe are clamped to it.
    """

    def __init__(self, name, universe, terms, source='', key=None):
        self.name = name
        key = key or f'inputs.{name}'
        if not isinstance(universe, (list, tuple)) or len(universe) != 2:
            raise ConfigError(source, f'{key}.universe', 'must be [min, max]')
        lo, hi = (_finite(source, f'{key}.universe', u) for u in universe)
        if not lo < hi:
            raise ConfigError(source, f'{key}.universe', f'min {lo} must be below max {hi}')
        if not isinstance(terms, dict) or len(terms) < 2:
            raise ConfigError(source, f'{key}.terms', 'needs at least two named terms')
        self.lo, self.hi = lo, hi
        self.names = list(terms)
        self.abc = []
        for term, abc in terms.items():
            tkey = f'{key}.terms.{term}'
            if not isinstance(abc, (list, tuple)) or len(abc) != 3:
                raise ConfigError(source, tkey, 'must be [left_foot, vertex, right_foot]')
            a, b, c = (_finite(source, tkey, v) for v in abc)
            if not (a <= b <= c and a < c):
                raise ConfigError(source, tkey, f'vertices out of order: {a}, {b}, {c} '
                                  '(need left_foot <= vertex <= right_foot)')
            self.abc.append((a, b, c))
        for (n0, (_, b0, _)), (n1, (_, b1, _)) in zip(zip(self.names, self.abc),
                                                      zip(self.names[1:], self.abc[1:])):
            if not b0 < b1:
                raise ConfigError(source, f'{key}.terms.{n1}',
                                  f'vertex {b1} must lie above the vertex {b0} of {n0}')
        self._check_coverage(source, key)
        self.index = {n: i for i, n in enumerate(self.names)}
        # A partition: no term reaches past its neighbours' vertices, so at most two
        # adjacent terms are active anywhere (true of the paper's Figs 3-4 shapes).
        self.is_partition = all(a1 >= b0 and c0 <= b1 for (_, b0, c0), (a1, b1, _)
                                in zip(self.abc, self.abc[1:]))
        # The set as the formulas read it (TERMS_HEADER).
        self.packed = [lo, hi, float(len(self.abc)), 1.0 if self.is_partition else 0.0] + [
            v[corner] for corner in range(3) for v in self.abc]

    def _check_coverage(self, source, key):
        """Every point of the universe must belong to some term with mu > 0;
        otherwise no rule fires there and the centre average is 0/0."""
        reach = self.abc[0][2]  # the left shoulder covers everything below its right foot
        for name, (a, b, c) in zip(self.names[1:], self.abc[1:]):
            if a >= reach:
                raise ConfigError(source, f'{key}.terms.{name}',
                                  f'no term covers the inputs between {reach} and {a}: '
                                  'no rule would fire there')
            reach = max(reach, c)

    def membership(self, x):
        """[membership of each term] at x (eq 29)."""
        n = len(self.abc)
        window = [0.0] * n
        mu = [0.0] * n
        first, count, _ = memberships(x, self.packed, window)
        for k in range(count):
            mu[first + k] = window[k]
        return mu

    def active(self, x):
        """[(term index, membership)] of the terms with membership > 0 at x."""
        return [(i, m) for i, m in enumerate(self.membership(x)) if m > 0.0]


# A term set as the formulas read it, one flat sequence (TermSet.packed):
# [lo, hi, n, partition (1.0 or 0.0), a_0 .. a_n-1, b_0 .., c_0 ..].
TERMS_HEADER = 4


@formula
def triangle(x, t, terms):
    """Eq 29: the membership at x of term t of a packed term set, the triangle
    (a_t, b_t, c_t); the first term is a left shoulder (1 below its vertex),
    the last a right shoulder (1 above its vertex), as in the paper's Figs 3-4."""
    n = int(terms[2])
    bt = terms[TERMS_HEADER + n + t]
    if x < bt:
        if t == 0:
            return 1.0
        at = terms[TERMS_HEADER + t]
        return (x - at) / (bt - at) if x > at else 0.0
    if x > bt:
        if t == n - 1:
            return 1.0
        ct = terms[TERMS_HEADER + 2 * n + t]
        return (ct - x) / (ct - bt) if x < ct else 0.0
    return 1.0


@formula
def memberships(x, terms, mu):
    """Eq 29 over the window of terms that can be active at x (clamped to the
    universe) of a packed term set of n terms: returns (first, count, n); mu[k]
    is the membership of term first + k, for k < count. A partition (no term reaches
    past its neighbours' vertices) has two: on [b_t, b_t+1] term t falls from 1
    and term t + 1 rises to 1 (the shoulders hold 1 beyond the outer
    vertices), eq 29's two sides written out, as `triangle` gives them
    (test_fuzzy_engine checks the two agree). Any other set: every term, by
    `triangle`."""
    n = int(terms[2])
    lo, hi = terms[0], terms[1]
    x = lo if x < lo else hi if x > hi else x
    if terms[3] == 0.0:
        for t in range(n):
            mu[t] = triangle(x, t, terms)
        return 0, n, n
    vb = TERMS_HEADER + n         # where the vertices b start
    t = 0
    b1 = terms[vb + 1]
    while t < n - 2 and b1 <= x:  # a scan: n is small, and a loop is cheap in both runs
        t += 1
        b1 = terms[vb + t + 1]
    b0 = terms[vb + t]
    if x <= b0:                   # at b_t, or left of the left shoulder's vertex
        mu[0] = 1.0
    else:
        c0 = terms[vb + n + t]
        mu[0] = (c0 - x) / (c0 - b0) if x < c0 else 0.0
    if x >= b1:                   # at b_t+1, or right of the right shoulder's vertex
        mu[1] = 1.0
    else:
        a1 = terms[TERMS_HEADER + t + 1]
        mu[1] = (x - a1) / (b1 - a1) if x > a1 else 0.0
    return t, 2, n


@formula
def fuzzy_evaluate(x, y, rows, columns, centres, n_out, product, mu_r, mu_c, out):
    """A two-input zero-order Sugeno system at (x, y) into out: eq 29 on both
    inputs (the packed term sets rows, columns; scratch mu_r, mu_c of n numbers
    each), then eq 20, out[o] = sum_ij w_ij y_oij / sum_ij w_ij over the rules
    of the active windows, w_ij = min(mu_i, mu_j) (or the product);
    centres[o * nr * nc + i * nc + j] is output o's consequent centre of rule
    (i, j). Rules are summed rows then columns ascending; two partitions' four
    rules are written out, in that order. A NaN input gives NaN outputs."""
    if x != x or y != y:
        for o in range(n_out):
            out[o] = math.nan
        return
    i0, kr, nr = memberships(x, rows, mu_r)
    j0, kc, nc = memberships(y, columns, mu_c)
    size = nr * nc
    if kr == 2 and kc == 2:
        r0, r1, c0, c1 = mu_r[0], mu_r[1], mu_c[0], mu_c[1]
        if product:
            w00, w01, w10, w11 = r0 * c0, r0 * c1, r1 * c0, r1 * c1
        else:
            w00 = r0 if r0 < c0 else c0
            w01 = r0 if r0 < c1 else c1
            w10 = r1 if r1 < c0 else c0
            w11 = r1 if r1 < c1 else c1
        den = w00 + w01 + w10 + w11
        b = i0 * nc + j0
        for o in range(n_out):
            out[o] = (w00 * centres[b] + w01 * centres[b + 1] + w10 * centres[b + nc]
                      + w11 * centres[b + nc + 1]) / den
            b += size
        return
    den = 0.0
    for o in range(n_out):
        out[o] = 0.0
    for p in range(kr):
        mi = mu_r[p]
        cell = (i0 + p) * nc + j0
        for q in range(kc):
            mj = mu_c[q]
            w = mi * mj if product else (mi if mi < mj else mj)
            den += w
            for o in range(n_out):
                out[o] += w * centres[o * size + cell + q]
    for o in range(n_out):
        out[o] /= den


@formula
def fuzzy_evaluate_points(xs, ys, n, rows, columns, centres, n_out, product, mu_r, mu_c, out1,
                          outs):
    """fuzzy_evaluate at each of the n input pairs (xs[k], ys[k]): outs[o, k]."""
    for k in range(n):
        fuzzy_evaluate(xs[k], ys[k], rows, columns, centres, n_out, product, mu_r, mu_c, out1)
        for o in range(n_out):
            outs[o, k] = out1[o]


class RuleTable:
    """A complete two-input table: one consequent term per output and cell."""

    def __init__(self, rows, columns, outputs, cells, source=''):
        self.rows, self.columns, self.outputs = rows, columns, list(outputs)
        self.cells = cells  # {(row_term, column_term): (output terms...)}
        self.source = source


class FuzzySystem:
    """Two inputs, one or more outputs, zero-order Sugeno with centre average.

    `rows` and `columns` are TermSets; `centres[o][i][j]` is the consequent
    centre of output o for row term i and column term j.
    """

    def __init__(self, rows, columns, table, output_centres, inference='min', source=''):
        if inference not in INFERENCE_METHODS:
            raise ConfigError(source, 'inference',
                              f'unknown method {inference!r}; use one of {", ".join(INFERENCE_METHODS)}')
        self.rows, self.columns, self.inference = rows, columns, inference
        self.outputs = list(table.outputs)
        self.centres = []
        for o, out in enumerate(self.outputs):
            if out not in output_centres:
                raise ConfigError(source, f'outputs.{out}', 'no centres given for this output')
            centres = output_centres[out]
            grid = []
            for rt in rows.names:
                row = []
                for ct in columns.names:
                    term = table.cells[(rt, ct)][o]
                    if term not in centres:
                        raise ConfigError(table.source, f'table.{rt}.{ct}',
                                          f'unknown {out} term {term!r}; known: {", ".join(centres)}')
                    row.append(float(centres[term]))
                grid.append(row)
            self.centres.append(grid)
        self.product = inference == 'product'
        # What fuzzy_evaluate reads: centres flattened output-major, scratch for memberships.
        self.n_out = len(self.centres)
        self.flat_centres = [v for grid in self.centres for row in grid for v in row]
        self._out = [0.0] * self.n_out
        self.arguments = (rows.packed, columns.packed, self.flat_centres, self.n_out,
                          self.product)
        self.evaluate = _evaluator(self.arguments, [0.0] * len(rows.abc),
                                   [0.0] * len(columns.abc), self._out)

    def __getstate__(self):          # the evaluate closure is rebuilt, not pickled
        state = dict(self.__dict__)
        del state['evaluate']
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self.evaluate = _evaluator(self.arguments, [0.0] * len(self.rows.abc),
                                   [0.0] * len(self.columns.abc), self._out)

    def evaluate_many(self, row_values, column_values):
        """Crisp outputs at arrays of input pairs: a tuple of arrays, one per output."""
        rv = np.asarray(row_values, dtype=float).ravel()
        cv = np.asarray(column_values, dtype=float).ravel()
        if rv.shape != cv.shape:
            raise ValueError(f'input arrays differ in length: {rv.size} and {cv.size}')
        out = np.empty((self.n_out, rv.size))
        rows, columns, centres = (np.asarray(v, dtype=float) for v in self.arguments[:3])
        fastest(fuzzy_evaluate_points)(
            rv, cv, rv.size, rows, columns, centres, self.n_out, self.product,
            np.zeros(len(self.rows.abc)), np.zeros(len(self.columns.abc)),
            np.zeros(self.n_out), out)
        return tuple(out)


def _evaluator(arguments, mu_r, mu_c, out):
    """FuzzySystem.evaluate(row_value, column_value): the crisp outputs (a
    tuple, one per output) at one input pair. A closure over the system's
    numbers, so that a call costs little more than the formula."""
    rows, columns, centres, n_out, product = arguments

    def evaluate(row_value, column_value):
        fuzzy_evaluate(row_value, column_value, rows, columns, centres, n_out, product, mu_r,
                       mu_c, out)
        return tuple(out)
    return evaluate


def equally_spaced_centres(terms, low, high):
    """Centres of equally spaced isosceles output triangles (the paper's
    'appropriate number of equally spaced isosceles triangles')."""
    terms = list(terms)
    step = (high - low) / (len(terms) - 1)
    return {t: low + k * step for k, t in enumerate(terms)}

