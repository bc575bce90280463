"""The FS and the PFLC/PFAC, as the project builds them from each preset in
config/controllers/, agree with an independent oracle (test/fuzzy_oracle.py:
pyfuzzylite terms and rule syntax built from the YAML files alone) to 1e-12,
at every pair of term vertices and feet and at 10,000 random inputs reaching
beyond the universes, with min and product inference, through both of the
engine's evaluation paths. Measured: at most 1.4e-15 (the FS's w_d), 4e-16
elsewhere. test_oracles_catch_mutations.py shows the same check failing when
one vertex or one rule cell differs."""
import numpy as np
import pytest

from fuzzy_oracle import CONFIG_DIR, SYSTEMS, assert_fuzzy_matches, oracle_system, sample_inputs
from hfuzzy_nav.core.presets import load_preset

# Every preset builds both fuzzy systems (the baselines' inherited ones too).
PRESET_FILES = sorted((CONFIG_DIR / 'controllers').glob('*.yaml'))


def engine_system(preset, section):
    return preset.steering_system if section == 'steering' else preset.loop_system


@pytest.mark.parametrize('inference', ['min', 'product'])
@pytest.mark.parametrize('section', list(SYSTEMS))
@pytest.mark.parametrize('preset_file', PRESET_FILES, ids=[p.stem for p in PRESET_FILES])
def test_engine_agrees_with_the_oracle(preset_file, section, inference):
    oracle = oracle_system(section, preset_file, inference)
    system = engine_system(load_preset(str(preset_file), [([section, 'inference'], inference)]),
                           section)
    rows, columns = sample_inputs(oracle)
    assert_fuzzy_matches(system, oracle, rows, columns)
    for out in oracle.evaluate(rows, columns):
        assert np.all(np.isfinite(out))
        assert np.ptp(out) > 0.1  # a non-trivial surface, not a constant


def test_the_oracle_has_one_rule_per_table_cell():
    fs = oracle_system('steering')
    loops = oracle_system('velocity_loops')
    assert len(fs.rule_text) == 7 * 4 and len(loops.rule_text) == 5 * 3
    assert 'if phi is PM and d_e is PS then v_d is PS and w_d is PB' in fs.rule_text
    assert 'if theta is NB and r is PB then u is NB' in loops.rule_text
