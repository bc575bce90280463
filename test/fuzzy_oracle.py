"""An independent fuzzy oracle, for tests only.

The FS (Table 2) and the PFLC/PFAC (Table 1) are built straight from the YAML
files (a controller preset, its `extends:` chain and its `rules_file`), read
here with yaml.safe_load, into pyfuzzylite engines made of pyfuzzylite's own
terms and its own rule syntax. Nothing is taken from hfuzzy_nav: not its
loaders, not its term sets, not its centres.

The conventions modelled (from the paper, DIGEST.md section 6, and the
project's documentation of its term sets):

- an input term [a, b, c] is a triangle with feet a, c and vertex b (eq 29);
  the first term of an input is a left shoulder (membership 1 everywhere below
  its vertex b, falling to 0 at c) and the last a right shoulder (rising from
  a to 1 at b and 1 everywhere above): pyfuzzylite Trapezoids with an
  infinite outer side;
- inputs are clamped to the input's `universe` (lock_range);
- an output given as {terms, range} has its centres equally spaced over the
  range, first term at the low end, last at the high end; {centres} gives them;
- one rule per table cell, `if ROW is T and COLUMN is T then OUT is T ...`,
  AND by min or product (the preset's `inference`), and the centre-average
  defuzzifier f = sum(mu_l c_l) / sum(mu_l) over the rules (eq 20): a
  Takagi-Sugeno weighted average of Constant terms, the activation degrees
  of rules that share a consequent summed (not maxed).
"""
import math
from pathlib import Path

import fuzzylite as fl
import numpy as np
import yaml

CONFIG_DIR = Path(__file__).resolve().parent.parent / 'config'

# The preset section of each fuzzy system and the rule table it uses.
SYSTEMS = {'steering': 'fuzzy_steering', 'velocity_loops': 'velocity_loop'}

# Engine against oracle, on the same inputs: both evaluate the same closed-form
# expressions, so only rounding separates them (measured: about 4e-16).
FUZZY_TOLERANCE = 1e-12


def _merge(base, override):
    out = dict(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


def read_preset(path):
    """A preset file's mapping with its `extends:` chain merged in (the child's keys win)."""
    path = Path(path)
    data = yaml.safe_load(path.read_text())
    parent = data.pop('extends', None)
    if parent is not None:
        data = _merge(read_preset(path.parent / parent), data)
    return data


def read_rules(preset):
    """The rule tables named by the preset's `rules_file` (relative to config/)."""
    path = Path(preset['rules_file'])
    if not path.is_absolute():
        path = CONFIG_DIR / path
    return yaml.safe_load(path.read_text())


def equally_spaced(terms, low, high):
    """Centres of n equally spaced isosceles triangles from `low` to `high`."""
    n = len(terms)
    return {t: low + (high - low) * k / (n - 1) for k, t in enumerate(terms)}


def _input_variable(name, spec):
    lo, hi = (float(u) for u in spec['universe'])
    items = list(spec['terms'].items())
    terms = []
    for k, (term, abc) in enumerate(items):
        a, b, c = (float(v) for v in abc)
        if k == 0:
            terms.append(fl.Trapezoid(term, -math.inf, -math.inf, b, c))   # left shoulder
        elif k == len(items) - 1:
            terms.append(fl.Trapezoid(term, a, b, math.inf, math.inf))     # right shoulder
        else:
            terms.append(fl.Triangle(term, a, b, c))
    return fl.InputVariable(name=name, minimum=lo, maximum=hi, lock_range=True, terms=terms)


def _output_centres(spec):
    if 'centres' in spec:
        return {t: float(c) for t, c in spec['centres'].items()}
    low, high = (float(v) for v in spec['range'])
    return equally_spaced(spec['terms'], low, high)


class OracleSystem:
    """One fuzzy system of a preset as a pyfuzzylite engine.

    `row` and `column` are the input names of the rule table (its rows and
    columns), `outputs` its outputs, `universes` {input: (lo, hi)} and
    `vertices` {input: sorted distinct term vertices and feet} for test inputs.
    """

    def __init__(self, preset, rules, section, inference=None):
        spec = preset[section]
        table = rules[SYSTEMS[section]]
        self.row, self.column = table['rows'], table['columns']
        self.outputs = list(table['outputs'])
        inference = inference or spec['inference']
        inputs = {name: _input_variable(name, spec['inputs'][name])
                  for name in (self.row, self.column)}
        self.universes = {name: (var.minimum, var.maximum) for name, var in inputs.items()}
        self.vertices = {name: sorted({float(v) for abc in spec['inputs'][name]['terms'].values()
                                       for v in abc}) for name in inputs}
        outputs = []
        for out in self.outputs:
            centres = _output_centres(spec['outputs'][out])
            outputs.append(fl.OutputVariable(
                name=out, minimum=min(centres.values()), maximum=max(centres.values()),
                defuzzifier=fl.WeightedAverage(), aggregation=fl.UnboundedSum(),
                terms=[fl.Constant(t, c) for t, c in centres.items()]))
        rule_text = []
        for row_term, cells in table['table'].items():
            for col_term, cell in zip(table['header'], cells):
                terms = [t.strip() for t in str(cell).split(',')]
                then = ' and '.join(f'{out} is {t}' for out, t in zip(self.outputs, terms))
                rule_text.append(f'if {self.row} is {row_term} and {self.column} is {col_term} '
                                 f'then {then}')
        self.rule_text = rule_text
        conjunction = {'min': fl.Minimum(), 'product': fl.AlgebraicProduct()}[inference]
        block = fl.RuleBlock(name='rules', conjunction=conjunction,
                             implication=fl.AlgebraicProduct(), activation=fl.General(),
                             rules=[fl.Rule.create(text) for text in rule_text])
        self.engine = fl.Engine(name=section, input_variables=list(inputs.values()),
                                output_variables=outputs, rule_blocks=[block])

    def evaluate(self, row_values, column_values):
        """The crisp outputs at arrays of inputs: one array per output."""
        self.engine.input_variable(self.row).value = np.asarray(row_values, dtype=float)
        self.engine.input_variable(self.column).value = np.asarray(column_values, dtype=float)
        with np.errstate(invalid='ignore'):   # inf/inf in the shoulders' unused branch
            self.engine.process()
        return [np.array(self.engine.output_variable(out).value, dtype=float, ndmin=1)
                for out in self.outputs]


def oracle_system(section, preset_path=CONFIG_DIR / 'controllers' / 'paper.yaml', inference=None):
    """The oracle of one section ('steering' or 'velocity_loops') of a preset file."""
    preset = read_preset(preset_path)
    return OracleSystem(preset, read_rules(preset), section, inference)


def sample_inputs(oracle, n=10_000, seed=2005):
    """(rows, columns): every pair of term vertices and feet (the kinks and the
    ties), then n uniform random pairs reaching half a universe beyond each side
    (both implementations clamp)."""
    rv, cv = oracle.vertices[oracle.row], oracle.vertices[oracle.column]
    grid_r, grid_c = (g.ravel() for g in np.meshgrid(rv, cv, indexing='ij'))
    rng = np.random.default_rng(seed)
    (rlo, rhi), (clo, chi) = oracle.universes[oracle.row], oracle.universes[oracle.column]
    rand_r = rng.uniform(rlo - 0.5 * (rhi - rlo), rhi + 0.5 * (rhi - rlo), n)
    rand_c = rng.uniform(clo - 0.5 * (chi - clo), chi + 0.5 * (chi - clo), n)
    return np.concatenate([grid_r, rand_r]), np.concatenate([grid_c, rand_c])


def fuzzy_differences(system, oracle, rows, columns):
    """{output: max |engine - oracle|} over the inputs, for the engine's scalar
    path (`evaluate`) and its batch path (`evaluate_many`) alike; `system` is
    the engine's FuzzySystem, called with the oracle's (row, column) order."""
    if list(system.outputs) != oracle.outputs:
        raise AssertionError(f'outputs differ: engine {system.outputs}, oracle {oracle.outputs}')
    want = oracle.evaluate(rows, columns)
    batch = system.evaluate_many(rows, columns)
    scalar = np.array([system.evaluate(r, c) for r, c in zip(rows, columns)]).T
    out = {}
    for name, w, b, s in zip(oracle.outputs, want, batch, scalar):
        diff = np.maximum(np.abs(w - np.asarray(b)), np.abs(w - s))
        out[name] = float(np.max(np.where(np.isnan(diff), np.inf, diff)))
    return out


def assert_fuzzy_matches(system, oracle, rows, columns, tolerance=FUZZY_TOLERANCE):
    """The check of test_fuzzy_matches_oracle.py (and of the mutation test):
    every output within `tolerance` of the oracle at every input. Returns the
    differences."""
    diffs = fuzzy_differences(system, oracle, rows, columns)
    bad = {k: v for k, v in diffs.items() if not v <= tolerance}
    if bad:
        raise AssertionError(f'engine and oracle differ by more than {tolerance}: {bad}')
    return diffs
