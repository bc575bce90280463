"""FS and PFLC agree with an independent implementation (pyfuzzylite) to
1e-12 on 10,000 random inputs, with min and product inference."""
import numpy as np
import pytest

from fuzzy_oracle import oracle_engine, oracle_evaluate
from hfuzzy_nav.core.presets import load_preset


@pytest.mark.parametrize('inference', ['min', 'product'])
@pytest.mark.parametrize('which', ['steering', 'velocity_loops'])
def test_agrees_with_pyfuzzylite(which, inference):
    preset = load_preset('paper', [([which, 'inference'], inference)])
    system = preset.steering_system if which == 'steering' else preset.loop_system
    rng = np.random.default_rng(2005)
    # Beyond the universes too: both clamp.
    rows = rng.uniform(system.rows.lo - 0.5, system.rows.hi + 0.5, 10_000)
    cols = rng.uniform(system.columns.lo - 0.5, system.columns.hi + 0.5, 10_000)
    expected = oracle_evaluate(oracle_engine(system), rows, cols)
    batch = system.evaluate_batch(rows, cols)
    scalar = np.array([system.evaluate(r, c) for r, c in zip(rows, cols)]).T
    assert len(expected) == len(batch) == len(system.outputs)
    for want, got_b, got_s in zip(expected, batch, scalar):
        assert np.max(np.abs(np.asarray(want) - got_b)) <= 1e-12
        assert np.max(np.abs(np.asarray(want) - got_s)) <= 1e-12
        assert np.ptp(got_b) > 0.1  # a non-trivial surface, not a constant
