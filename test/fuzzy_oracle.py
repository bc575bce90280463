"""An independent implementation for tests only: the same fuzzy system built
with pyfuzzylite (TakagiSugeno, Constant consequents, weighted average)."""
import fuzzylite as fl


def _terms(term_set):
    terms = []
    last = len(term_set.abc) - 1
    for k, (name, (a, b, c)) in enumerate(zip(term_set.names, term_set.abc)):
        if k == 0:
            terms.append(fl.Ramp(name, c, b))      # left shoulder: 1 below b
        elif k == last:
            terms.append(fl.Ramp(name, a, b))      # right shoulder: 1 above b
        else:
            terms.append(fl.Triangle(name, a, b, c))
    return terms


def oracle_engine(system):
    """A fuzzylite Engine equal in meaning to `system` (a FuzzySystem)."""
    rows, cols = system.rows, system.columns
    inputs = [fl.InputVariable(name='rowin', minimum=rows.lo, maximum=rows.hi, lock_range=True,
                               terms=_terms(rows)),
              fl.InputVariable(name='colin', minimum=cols.lo, maximum=cols.hi, lock_range=True,
                               terms=_terms(cols))]
    outputs, rules = [], []
    for o, grid in enumerate(system.centres):
        name = f'out{o}'
        terms = []
        for i, rt in enumerate(rows.names):
            for j, ct in enumerate(cols.names):
                terms.append(fl.Constant(f'c_{rt}_{ct}', grid[i][j]))
                rules.append(fl.Rule.create(f'if rowin is {rt} and colin is {ct} '
                                            f'then {name} is c_{rt}_{ct}'))
        outputs.append(fl.OutputVariable(name=name, minimum=-1e9, maximum=1e9,
                                         defuzzifier=fl.WeightedAverage(), aggregation=None,
                                         terms=terms))
    conj = fl.AlgebraicProduct() if system.inference == 'product' else fl.Minimum()
    block = fl.RuleBlock(name='rules', conjunction=conj, implication=fl.AlgebraicProduct(),
                         activation=fl.General(), rules=rules)
    return fl.Engine(name='oracle', input_variables=inputs, output_variables=outputs,
                     rule_blocks=[block])


def oracle_evaluate(engine, row_values, col_values):
    """Outputs of the oracle at arrays of inputs: one array per output."""
    engine.input_variable('rowin').value = row_values
    engine.input_variable('colin').value = col_values
    engine.process()
    return [ov.value for ov in engine.output_variables]
