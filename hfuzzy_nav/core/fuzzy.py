"""Fuzzy engine of the paper's section 3: triangular terms (eq 29),
two-input rule tables, min or product inference and the centre-average
defuzzifier (eq 20).

Two evaluation paths share one set of numbers and one summation order, so
they agree bit for bit: `evaluate` (scalar, for control loops: only the
active terms are visited) and `evaluate_batch` (numpy, arrays of inputs).
"""
import numpy as np

from hfuzzy_nav.core.config import finite_number as _finite
from hfuzzy_nav.core.errors import ConfigError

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
        arr = np.array(self.abc)
        self._a, self._b, self._c = arr[:, 0], arr[:, 1], arr[:, 2]
        last = len(self.abc) - 1
        # (a, b, c, is_left_shoulder, is_right_shoulder) for the hot path.
        self._fast = [(a, b, c, i == 0, i == last) for i, (a, b, c) in enumerate(self.abc)]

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

    def active(self, x):
        """[(term index, membership)] of the terms with membership > 0 at x."""
        x = self.lo if x < self.lo else self.hi if x > self.hi else x
        out = []
        for i, (a, b, c, left, right) in enumerate(self._fast):
            if x < b:
                if left:
                    out.append((i, 1.0))
                elif x > a:
                    out.append((i, (x - a) / (b - a)))
            elif x > b:
                if right:
                    out.append((i, 1.0))
                elif x < c:
                    out.append((i, (c - x) / (c - b)))
            else:
                out.append((i, 1.0))
        return out

    def adjacent_memberships(self, x):
        """For a partition: (index i, membership of term i, of term i+1) at each x,
        with the formulas of `active` (so the two paths agree bit for bit): on
        [b_i, b_i+1] term i falls and term i+1 rises; beyond the outer vertices
        the shoulders hold 1."""
        x = np.clip(np.asarray(x, dtype=float), self.lo, self.hi)
        n = len(self.abc)
        i = np.clip(np.searchsorted(self._b, x, side='right') - 1, 0, n - 2)
        b_lo, c_lo = self._b[i], self._c[i]
        a_hi, b_hi = self._a[i + 1], self._b[i + 1]
        with np.errstate(divide='ignore', invalid='ignore'):
            mu_lo = np.where(x < c_lo, (c_lo - x) / (c_lo - b_lo), 0.0)
            mu_hi = np.where(x > a_hi, (x - a_hi) / (b_hi - a_hi), 0.0)
        mu_lo = np.where(x < b_lo, 1.0, mu_lo)    # left shoulder, below its vertex
        mu_hi = np.where(x > b_hi, 1.0, mu_hi)    # right shoulder, above its vertex
        return i, mu_lo, mu_hi

    def memberships(self, x):
        """Membership of every term at each x: array of shape (terms, len(x))."""
        x = np.clip(np.asarray(x, dtype=float), self.lo, self.hi)
        mu = np.zeros((len(self.abc), x.size))
        for i, (a, b, c, left, right) in enumerate(self._fast):
            below = x < b
            above = x > b
            rise = 1.0 if left else np.where(x > a, (x - a) / (b - a) if b > a else 0.0, 0.0)
            fall = 1.0 if right else np.where(x < c, (c - x) / (c - b) if c > b else 0.0, 0.0)
            mu[i] = np.where(below, rise, np.where(above, fall, 1.0))
        return mu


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
        self._product = inference == 'product'

    def evaluate(self, row_value, column_value):
        """Crisp outputs (a tuple, one per output) at one input pair."""
        act_r = self.rows.active(row_value)
        act_c = self.columns.active(column_value)
        product = self._product
        centres = self.centres
        n = len(centres)
        if n == 2:  # the fuzzy steering's (v_d, w_d): unrolled for speed
            c0, c1 = centres
            num0 = num1 = den = 0.0
            for i, mi in act_r:
                r0, r1 = c0[i], c1[i]
                for j, mj in act_c:
                    w = mi * mj if product else (mi if mi < mj else mj)
                    num0 += w * r0[j]
                    num1 += w * r1[j]
                    den += w
            return num0 / den, num1 / den
        nums = [0.0] * n
        den = 0.0
        for i, mi in act_r:
            for j, mj in act_c:
                w = mi * mj if product else (mi if mi < mj else mj)
                for o in range(n):
                    nums[o] += w * centres[o][i][j]
                den += w
        return tuple(num / den for num in nums)

    def evaluate_batch(self, row_values, column_values):
        """Crisp outputs at arrays of input pairs: a tuple of arrays, one per output."""
        rv = np.asarray(row_values, dtype=float).ravel()
        cv = np.asarray(column_values, dtype=float).ravel()
        if rv.shape != cv.shape:
            raise ValueError(f'input arrays differ in length: {rv.size} and {cv.size}')
        if self.rows.is_partition and self.columns.is_partition:
            return self._evaluate_partitions(rv, cv)
        mu_r = self.rows.memberships(rv)
        mu_c = self.columns.memberships(cv)
        nums = [np.zeros(rv.size) for _ in self.centres]
        den = np.zeros(rv.size)
        # Same order of summation as `evaluate`; inactive rules add exact zeros.
        for i in range(mu_r.shape[0]):
            mi = mu_r[i]
            for j in range(mu_c.shape[0]):
                w = mi * mu_c[j] if self._product else np.minimum(mi, mu_c[j])
                for o, grid in enumerate(self.centres):
                    nums[o] += w * grid[i][j]
                den += w
        return tuple(num / den for num in nums)


    def _evaluate_partitions(self, rv, cv):
        """Batch path for partitions: only the 2 x 2 adjacent rules, summed in the
        scalar path's order (rows, then columns, ascending), so results agree bit for bit."""
        ir, r0, r1 = self.rows.adjacent_memberships(rv)
        ic, c0, c1 = self.columns.adjacent_memberships(cv)
        ncols = len(self.columns.abc)
        flat = ir * ncols + ic
        grids = [np.asarray(g, dtype=float).ravel() for g in self.centres]
        nums = [np.zeros(rv.size) for _ in grids]
        den = np.zeros(rv.size)
        for offset_r, mi in ((0, r0), (ncols, r1)):
            for offset_c, mj in ((0, c0), (1, c1)):
                w = mi * mj if self._product else np.minimum(mi, mj)
                index = flat + (offset_r + offset_c)
                for num, grid in zip(nums, grids):
                    num += w * grid.take(index)
                den += w
        return tuple(num / den for num in nums)


def equally_spaced_centres(terms, low, high):
    """Centres of equally spaced isosceles output triangles (the paper's
    'appropriate number of equally spaced isosceles triangles')."""
    terms = list(terms)
    step = (high - low) / (len(terms) - 1)
    return {t: low + k * step for k, t in enumerate(terms)}

