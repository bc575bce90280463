"""Rule tables in YAML that read like the paper's Tables 1 and 2, and the
fuzzy systems built from a table plus a controller preset's terms."""
from hfuzzy_nav.core.config import Section, finite_number
from hfuzzy_nav.core.errors import ConfigError
from hfuzzy_nav.core.fuzzy import FuzzySystem, RuleTable, TermSet, equally_spaced_centres


def parse_table(data, source, key):
    """A RuleTable from one table mapping (rows, columns, outputs, header, table)."""
    sec = Section(data, source, f'{key}.')
    sec.check_known({'rows', 'columns', 'outputs', 'header', 'table'})
    rows, columns = sec.raw('rows'), sec.raw('columns')
    outputs = sec.raw('outputs')
    header = sec.raw('header')
    table = sec.raw('table')
    if not isinstance(outputs, list) or not outputs:
        raise ConfigError(source, f'{key}.outputs', 'must be a non-empty list of output names')
    if not isinstance(header, list) or len(set(header)) != len(header) or not header:
        raise ConfigError(source, f'{key}.header', 'must list the column terms once each')
    if not isinstance(table, dict) or not table:
        raise ConfigError(source, f'{key}.table', 'must map each row term to its cells')
    cells = {}
    for row_term, row in table.items():
        rkey = f'{key}.table.{row_term}'
        if not isinstance(row, list):
            raise ConfigError(source, rkey, 'must be a list of cells, one per column')
        if len(row) != len(header):
            what = 'missing' if len(row) < len(header) else 'extra'
            raise ConfigError(source, rkey, f'{what} cell: {len(row)} cells for '
                              f'{len(header)} columns ({", ".join(header)})')
        for col_term, cell in zip(header, row):
            terms = [t.strip() for t in str(cell).split(',')]
            if len(terms) != len(outputs) or not all(terms):
                raise ConfigError(source, f'{rkey}.{col_term}',
                                  f'cell {cell!r} must name {len(outputs)} term(s): {", ".join(outputs)}')
            cells[(str(row_term), str(col_term))] = tuple(terms)
    return RuleTable(rows, columns, outputs, cells, source)


def load_tables(data, source):
    return {name: parse_table(body, source, name) for name, body in data.items()}


def build_system(table, inputs_section, outputs_section, inference):
    """A FuzzySystem from a rule table and a preset's input terms and output scales.

    `inputs_section` maps each input name to {universe, terms, optional scale};
    `outputs_section` maps each output name to {terms: [...], range: [lo, hi]}
    (equally spaced centres) or {centres: {term: value}}, and an optional scale.
    An input's `scale` multiplies its universe and every vertex (the input divided
    by it before fuzzification); an output's multiplies its centres. Absent, it is 1
    and the numbers are used as written.
    """
    src = inputs_section.source
    term_sets = {}
    for name in (table.rows, table.columns):
        sec = inputs_section.section(name)
        sec.check_known({'universe', 'terms', 'scale'})
        scale = _scale(sec)
        universe, terms = sec.raw('universe'), sec.raw('terms')
        if scale != 1.0:
            universe = _times(universe, scale)
            if isinstance(terms, dict):
                terms = {t: _times(abc, scale) for t, abc in terms.items()}
        term_sets[name] = TermSet(name, universe, terms, src, key=sec.prefix.rstrip('.'))
    rows, cols = term_sets[table.rows], term_sets[table.columns]
    # Every table row/column must be a defined term and every term must have a row/column.
    row_terms = {r for r, _ in table.cells}
    col_terms = {c for _, c in table.cells}
    for terms, tset, what in ((row_terms, rows, 'row'), (col_terms, cols, 'column')):
        for t in terms:
            if t not in tset.index:
                raise ConfigError(table.source, f'table {what} {t}',
                                  f'unknown term of {tset.name}; known: {", ".join(tset.names)}')
        for t in tset.names:
            if t not in terms:
                raise ConfigError(table.source, f'table {what} {t}',
                                  f'missing: the {tset.name} term {t} has no {what} in the table')
    centres = {}
    for out in table.outputs:
        sec = outputs_section.section(out)
        scale = _scale(sec)
        if 'centres' in sec.data:
            sec.check_known({'centres', 'scale'})
            raw = sec.raw('centres')
            if not isinstance(raw, dict):
                raise ConfigError(src, sec.key('centres'), 'must map term names to centres')
            centres[out] = {t: finite_number(src, sec.key(f'centres.{t}'), v) for t, v in raw.items()}
        else:
            sec.check_known({'terms', 'range', 'scale'})
            terms = sec.raw('terms')
            rng = sec.raw('range')
            if not isinstance(terms, list) or len(terms) < 2:
                raise ConfigError(src, sec.key('terms'), 'must list at least two term names')
            if not isinstance(rng, list) or len(rng) != 2:
                raise ConfigError(src, sec.key('range'), 'must be [low, high]')
            lo, hi = (finite_number(src, sec.key('range'), v) for v in rng)
            if not lo < hi:
                raise ConfigError(src, sec.key('range'), f'low {lo} must be below high {hi}')
            centres[out] = equally_spaced_centres(terms, lo, hi)
        if scale != 1.0:
            centres[out] = {t: c * scale for t, c in centres[out].items()}
    return FuzzySystem(rows, cols, table, centres, inference, src)


def _scale(sec):
    """A term set's `scale`: a finite number > 0, 1 when absent."""
    if 'scale' not in sec.data:
        return 1.0
    value = finite_number(sec.source, sec.key('scale'), sec.raw('scale'))
    if not value > 0.0:
        raise ConfigError(sec.source, sec.key('scale'), f'must be > 0, got {value}')
    return value


def _times(values, scale):
    """A list of numbers times `scale`; anything else unchanged, for TermSet to refuse."""
    if isinstance(values, (list, tuple)) and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return [v * scale for v in values]
    return values
