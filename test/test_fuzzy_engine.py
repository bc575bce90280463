"""The fuzzy engine: terms of eq 29, centre average of eq 20, validation."""
import math

import numpy as np
import pytest

from hfuzzy_nav.core.presets import load_preset
from hfuzzy_nav.core.errors import ConfigError
from hfuzzy_nav.core.fuzzy import FuzzySystem, RuleTable, TermSet
from hfuzzy_nav.core.rule_tables import parse_table

TERMS = {'N': [-1.0, -1.0, 0.0], 'Z': [-1.0, 0.0, 1.0], 'P': [0.0, 1.0, 1.0]}


def two_by_three(inference='min'):
    rows = TermSet('a', [-1.0, 1.0], TERMS)
    cols = TermSet('b', [-1.0, 1.0], TERMS)
    cells = {(r, c): (f'{r}{c}',) for r in 'NZP' for c in 'NZP'}
    centres = {'out': {f'{r}{c}': float(3 * i + j) for i, r in enumerate('NZP')
                       for j, c in enumerate('NZP')}}
    return FuzzySystem(rows, cols, RuleTable('a', 'b', ['out'], cells), centres, inference)


def test_triangle_memberships_follow_eq_29():
    ts = TermSet('x', [-1.0, 1.0], TERMS)
    assert dict(ts.active(0.25)) == {1: 0.75, 2: 0.25}
    assert dict(ts.active(0.0)) == {1: 1.0}


def test_shoulders_hold_full_membership_at_the_universe_ends():
    ts = TermSet('x', [-1.0, 1.0], TERMS)
    assert dict(ts.active(-1.0)) == {0: 1.0}
    assert dict(ts.active(5.0)) == {2: 1.0}  # clamped to the universe
    assert ts.membership(-7.0) == [1.0, 0.0, 0.0]


def test_centre_average_of_two_active_rules():
    fs = two_by_three('min')
    # a = 0.5: Z 0.5, P 0.5; b = 0: Z 1. Rules ZZ (4) and PZ (7) with weight 0.5 each.
    assert fs.evaluate(0.5, 0.0)[0] == pytest.approx(5.5)
    fp = two_by_three('product')
    # a = 0.5, b = 0.5: weights ZZ .25, ZP .25, PZ .25, PP .25 -> mean of 4, 5, 7, 8
    assert fp.evaluate(0.5, 0.5)[0] == pytest.approx(6.0)


def test_never_nan_anywhere_on_a_dense_grid():
    preset = load_preset('paper')
    for system in (preset.steering_system, preset.loop_system):
        r, c = np.meshgrid(np.linspace(system.rows.lo - 1, system.rows.hi + 1, 301),
                           np.linspace(system.columns.lo - 1, system.columns.hi + 1, 301))
        for out in system.evaluate_many(r, c):
            assert np.all(np.isfinite(out))


def test_vertices_out_of_order_are_rejected_with_the_key():
    with pytest.raises(ConfigError, match=r'inputs.x.terms.Z: vertices out of order'):
        TermSet('x', [-1.0, 1.0], dict(TERMS, Z=[0.5, 0.0, 1.0]), 'f.yaml')


def test_term_vertices_must_increase_along_the_universe():
    with pytest.raises(ConfigError, match=r'terms.P: vertex'):
        TermSet('x', [-1.0, 1.0], {'N': [-1, -1, 0], 'Z': [-1, 0, 1], 'P': [-0.5, -0.2, 1]})


def test_a_region_where_no_rule_fires_is_rejected():
    gap = {'N': [-1.0, -1.0, -0.5], 'Z': [-0.2, 0.0, 1.0], 'P': [0.0, 1.0, 1.0]}
    with pytest.raises(ConfigError, match=r'no term covers the inputs between -0.5 and -0.2'):
        TermSet('x', [-1.0, 1.0], gap, 'f.yaml')


def test_non_numeric_vertex_is_rejected():
    with pytest.raises(ConfigError, match=r'terms.Z: expected a number'):
        TermSet('x', [-1.0, 1.0], dict(TERMS, Z=[-1, 'zero', 1]))
    with pytest.raises(ConfigError, match=r'finite'):
        TermSet('x', [-1.0, 1.0], dict(TERMS, Z=[-1, math.nan, 1]))


TABLE = {'rows': 'a', 'columns': 'b', 'outputs': ['out'], 'header': ['N', 'Z', 'P'],
         'table': {'N': ['NN', 'NZ', 'NP'], 'Z': ['ZN', 'ZZ', 'ZP'], 'P': ['PN', 'PZ', 'PP']}}


def test_missing_and_extra_cells_are_rejected():
    short = dict(TABLE, table=dict(TABLE['table'], Z=['ZN', 'ZZ']))
    with pytest.raises(ConfigError, match=r'rules.yaml: t.table.Z: missing cell'):
        parse_table(short, 'rules.yaml', 't')
    long = dict(TABLE, table=dict(TABLE['table'], Z=['ZN', 'ZZ', 'ZP', 'ZQ']))
    with pytest.raises(ConfigError, match=r't.table.Z: extra cell'):
        parse_table(long, 'rules.yaml', 't')


def test_unknown_consequent_term_is_rejected():
    from hfuzzy_nav.core.config import Section
    from hfuzzy_nav.core.rule_tables import build_system
    table = parse_table(dict(TABLE, table=dict(TABLE['table'], P=['PN', 'PZ', 'XX'])), 'r.yaml', 't')
    inputs = Section({'a': {'universe': [-1, 1], 'terms': TERMS},
                      'b': {'universe': [-1, 1], 'terms': TERMS}}, 'p.yaml', 'inputs.')
    names = [f'{r}{c}' for r in 'NZP' for c in 'NZP']
    outputs = Section({'out': {'terms': names, 'range': [0, 8]}}, 'p.yaml', 'outputs.')
    with pytest.raises(ConfigError, match=r"r.yaml: table.P.P: unknown out term 'XX'"):
        build_system(table, inputs, outputs, 'min')


def test_unknown_row_term_is_rejected():
    from hfuzzy_nav.core.config import Section
    from hfuzzy_nav.core.rule_tables import build_system
    rows = dict(TABLE['table'])
    rows['Q'] = rows.pop('P')
    table = parse_table(dict(TABLE, table=rows), 'r.yaml', 't')
    inputs = Section({'a': {'universe': [-1, 1], 'terms': TERMS},
                      'b': {'universe': [-1, 1], 'terms': TERMS}}, 'p.yaml', 'inputs.')
    outputs = Section({'out': {'terms': ['x', 'y'], 'range': [0, 1]}}, 'p.yaml', 'outputs.')
    with pytest.raises(ConfigError, match=r'table row Q: unknown term of a'):
        build_system(table, inputs, outputs, 'min')


def test_unknown_inference_method_is_rejected():
    with pytest.raises(ConfigError, match=r"inference: unknown method 'max'"):
        two_by_three('max')


@pytest.mark.parametrize('inference', ['min', 'product'])
def test_overlapping_terms_that_are_not_a_partition_fire_every_rule_they_cover(inference):
    """Three active terms at once: the engine equals eqs 29 and 20 written out
    over every rule, with the triangles computed here."""
    wide = {'N': [-1.0, -1.0, 0.6], 'Z': [-0.8, 0.0, 0.8], 'P': [-0.6, 1.0, 1.0]}
    rows = TermSet('a', [-1.0, 1.0], wide)
    cols = TermSet('b', [-1.0, 1.0], TERMS)
    cells = {(r, c): (f'{r}{c}',) for r in 'NZP' for c in 'NZP'}
    centres = {'out': {f'{r}{c}': float(3 * i - j) for i, r in enumerate('NZP')
                       for j, c in enumerate('NZP')}}
    fs = FuzzySystem(rows, cols, RuleTable('a', 'b', ['out'], cells), centres, inference)

    def mu(terms, x, k):
        a, b, c = list(terms.values())[k]
        if (k == 0 and x <= b) or (k == len(terms) - 1 and x >= b):
            return 1.0
        return max(0.0, min((x - a) / (b - a) if b > a else 1.0, (c - x) / (c - b) if c > b else 1.0))
    rng = np.random.default_rng(3)
    for x, y in zip(rng.uniform(-1.0, 1.0, 500), rng.uniform(-1.0, 1.0, 500)):
        num = den = 0.0
        for i, r in enumerate('NZP'):
            for j, c in enumerate('NZP'):
                mi, mj = mu(wide, x, i), mu(TERMS, y, j)
                w = mi * mj if inference == 'product' else min(mi, mj)
                num += w * centres['out'][f'{r}{c}']
                den += w
        assert fs.evaluate(x, y)[0] == pytest.approx(num / den, abs=1e-12)
    assert len(rows.active(0.1)) == 3




@pytest.mark.parametrize('preset', ['paper', 'enhanced'])
def test_a_partitions_window_is_eq_29_term_by_term(preset):
    """memberships() writes a partition's two sides of eq 29 out; triangle() is
    eq 29 for any term: at every vertex, foot, between them and beyond the
    universe they must agree, and every term outside the window must be 0."""
    from hfuzzy_nav.core.fuzzy import memberships, triangle
    p = load_preset(preset)
    for ts in (p.steering_system.rows, p.steering_system.columns, p.loop_system.rows,
               p.loop_system.columns):
        assert ts.is_partition
        corners = sorted({v for abc in ts.abc for v in abc} | {ts.lo, ts.hi})
        xs = corners + [0.5 * (a + b) for a, b in zip(corners, corners[1:])] + [
            ts.lo - 1.0, ts.hi + 1.0] + list(np.linspace(ts.lo, ts.hi, 997))
        mu = [0.0] * len(ts.abc)
        for x in xs:
            first, count, _ = memberships(x, ts.packed, mu)
            assert count == 2
            clamped = min(max(x, ts.lo), ts.hi)
            for t in range(len(ts.abc)):
                want = triangle(clamped, t, ts.packed)
                got = mu[t - first] if first <= t < first + 2 else 0.0
                assert got == want, (ts.name, x, t)


@pytest.mark.parametrize('preset', ['paper', 'enhanced'])
@pytest.mark.parametrize('inference', ['min', 'product'])
def test_the_written_out_partition_case_equals_the_general_one(preset, inference):
    """fuzzy_evaluate on the preset's partitions (two-term windows, four rules
    written out) against the same sets flagged as no partition (every term by
    triangle(), every rule by the general sum, zero weights included): equal
    (the zero weights add exact zeros)."""
    from hfuzzy_nav.core.fuzzy import fuzzy_evaluate
    rng = np.random.default_rng(3)
    p = load_preset(preset)
    for system in (p.steering_system, p.loop_system):
        rows, columns, centres, n_out, _ = system.arguments
        general_rows, general_columns = list(rows), list(columns)
        general_rows[3] = general_columns[3] = 0.0          # the partition flag off
        n = max(len(system.rows.abc), len(system.columns.abc))
        xs = rng.uniform(system.rows.lo - 0.5, system.rows.hi + 0.5, 3000).tolist() + [
            b for _, b, _ in system.rows.abc]
        ys = rng.uniform(system.columns.lo - 0.5, system.columns.hi + 0.5, len(xs)).tolist()
        for x, y in zip(xs, ys):
            fast, general = [0.0] * n_out, [0.0] * n_out
            fuzzy_evaluate(x, y, rows, columns, centres, n_out, inference == 'product',
                           [0.0] * n, [0.0] * n, fast)
            fuzzy_evaluate(x, y, general_rows, general_columns, centres, n_out,
                           inference == 'product', [0.0] * n, [0.0] * n, general)
            assert fast == general, (x, y)
