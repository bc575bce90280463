"""The batch simulator's compiled formulas (sim/compiled.py) are the plain
ones in machine code: each twin gives the plain function's numbers exactly
on inputs across their ranges, every formula module is compiled, and the
disk cache is keyed by the formulas' source."""
import math

import numpy as np
import pytest

from hfuzzy_nav.core import formula as registry
from hfuzzy_nav.core.baselines import kanayama_command, pi_wheel_voltages
from hfuzzy_nav.core.dead_reckoning import odometry_step, wrap_angle
from hfuzzy_nav.core.fuzzy import fuzzy_evaluate
from hfuzzy_nav.core.presets import load_preset
from hfuzzy_nav.core.robot import load_robot
from hfuzzy_nav.core.steering import posture_error
from hfuzzy_nav.core.velocity_control import fuzzy_wheel_voltages
from hfuzzy_nav.sim import compiled as compiled_module
from sim_plant.dynamics import plant_coefficients, plant_steps
from sim_plant.encoders import encoder_reading

RNG = np.random.default_rng(11)


@pytest.fixture(scope='module')
def twin():
    compiled_module.compile_formulas()
    return compiled_module.compiled


def test_every_formula_has_a_twin_and_lives_in_a_listed_module():
    twins = compiled_module.compile_formulas()
    assert set(twins) == set(registry.FORMULAS.values())
    modules = {fn.__module__ for fn in registry.FORMULAS.values()}
    assert modules == set(compiled_module.FORMULA_MODULES)


def test_whole_steps_are_called_and_the_small_formulas_inlined():
    twins = compiled_module.compile_formulas()
    assert fuzzy_wheel_voltages in registry.CALLED and plant_steps in registry.CALLED
    assert fuzzy_evaluate not in registry.CALLED
    for fn, compiled_fn in twins.items():
        want = 'never' if fn in registry.CALLED else 'always'
        assert compiled_fn.targetoptions['inline'] == want, fn.__qualname__


def test_hypot_and_the_chord_factor_are_the_same_bits_in_both_runs(twin):
    """math.hypot is not (numba calls the C library's, CPython has its own): the
    formulas' hypot is, and so is chord_factor on both sides of its series."""
    from hfuzzy_nav.core.dead_reckoning import chord_factor
    xs, ys = RNG.normal(size=20000), RNG.normal(size=20000)
    assert all(registry.hypot(x, y) == twin(registry.hypot)(x, y)
               for x, y in zip(xs.tolist(), ys.tolist()))
    hs = RNG.uniform(-0.05, 0.05, 20000).tolist() + [0.0, 0.01, -0.01]
    assert all(chord_factor(h) == twin(chord_factor)(h) for h in hs)


def test_wrap_angle_is_fmod_wrapping(twin):
    """The old definition, fmod(a + pi, 2 pi) (+ 2 pi if <= 0) - pi, bit for bit
    where its remainder is exact."""
    def by_fmod(a):
        a = math.fmod(a + math.pi, 2.0 * math.pi)
        return (a + 2.0 * math.pi if a <= 0.0 else a) - math.pi
    values = list(RNG.uniform(-3 * math.pi, 3 * math.pi, 2000)) + [
        math.pi, -math.pi, 0.0, -0.0, 3 * math.pi, math.nextafter(math.pi, 4)]
    for a in values:
        assert wrap_angle(a) == by_fmod(a) == twin(wrap_angle)(a), a
    assert math.isnan(wrap_angle(math.inf)) and math.isnan(twin(wrap_angle)(math.nan))


def test_fuzzy_systems(twin):
    for name in ('paper', 'enhanced'):
        preset = load_preset(name)
        for system in (preset.steering_system, preset.loop_system):
            r, c = system.rows, system.columns
            xs = list(RNG.uniform(r.lo - 1, r.hi + 1, 500)) + [b for _, b, _ in r.abc]
            ys = list(RNG.uniform(c.lo - 1, c.hi + 1, 500)) + [b for _, b, _ in c.abc]
            args = [np.asarray(a, dtype=float) if isinstance(a, list) else a
                    for a in system.arguments]
            for x, y in zip(xs, ys[:len(xs)]):
                want = system.evaluate(x, y)
                out = np.zeros(system.n_out)
                twin(fuzzy_evaluate)(x, y, *args, np.zeros(len(r.abc)), np.zeros(len(c.abc)), out)
                assert tuple(out) == want, (x, y)


def test_steering_odometry_and_baselines(twin):
    for _ in range(300):
        pose = tuple(RNG.uniform(-2, 2, 6))
        assert posture_error(*pose) == twin(posture_error)(*pose)
        gains = tuple(RNG.uniform(0, 5, 3))
        ref = tuple(RNG.uniform(-1, 1, 2))
        assert kanayama_command(*pose, *ref, *gains) == twin(kanayama_command)(*pose, *ref, *gains)
        wheels = tuple(RNG.uniform(-3, 3, 4))
        for exact in (False, True):
            args = wheels + (0.01, 0.1, 0.25, exact) + tuple(RNG.uniform(-5, 5, 3))
            assert odometry_step(*args) == twin(odometry_step)(*args)


def test_velocity_loops(twin):
    robot = load_robot()
    for name, supply in (('paper', robot.supply_voltage_V), ('enhanced', 3.0)):
        ctl = load_preset(name).make_velocity_controller(supply, robot.wheel_radius_m,
                                                         robot.half_track_m)
        rows, columns, centres, _, product = ctl.linear.system.arguments
        args = [np.asarray(a, dtype=float) for a in (rows, columns, centres)] + [product]
        state_py, state_nb = [0.0] * 6, np.zeros(6)
        lin, ang = np.array(ctl.linear.gains), np.array(ctl.angular.gains)
        for _ in range(400):
            cmd = tuple(RNG.uniform(-1.5, 1.5, 4))
            a = fuzzy_wheel_voltages(*cmd, 0.01, 0.01, supply, state_py, ctl.linear.gains,
                                     ctl.angular.gains, rows, columns, centres, product,
                                     [0.0] * 16, [0.0] * 16, [0.0, 0.0])
            b = twin(fuzzy_wheel_voltages)(*cmd, 0.01, 0.01, supply, state_nb, lin, ang, *args,
                                           np.zeros(16), np.zeros(16), np.zeros(2))
            assert a == b and state_py == state_nb.tolist()
        pi_py, pi_nb = [0.0, 0.0], np.zeros(2)
        for _ in range(400):
            cmd = tuple(RNG.uniform(-1.5, 1.5, 4))
            gains = (2.0, 40.0, 0.5, robot.wheel_radius_m, robot.half_track_m, supply)
            assert pi_wheel_voltages(*cmd, 0.01, *gains, pi_py) == \
                twin(pi_wheel_voltages)(*cmd, 0.01, *gains, pi_nb)
            assert pi_py == pi_nb.tolist()


def test_plant_and_encoders(twin):
    robot = load_robot(overrides={'payload_kg': 30.0, 'coulomb_friction_Nm': 1.0,
                                  'slope_rad': 0.05, 'disturbance_force_N': 5.0})
    c = plant_coefficients(robot)
    s_py = s_nb = (0.0,) * 10
    cn = np.array(c)
    for k in range(500):
        volts = tuple(RNG.uniform(-30, 30, 4)) + (bool(k % 2),)
        substeps = 1 if k % 2 else 1 + k % 5
        s_py = plant_steps(c, substeps, *s_py, *volts)
        s_nb = twin(plant_steps)(cn, substeps, *s_nb, *volts)
        assert s_py == s_nb
    for angle in RNG.uniform(-100, 100, 200):
        for tick, std in ((0.0, 0.0), (2 * math.pi / 512, 0.0), (2 * math.pi / 512, 1e-3)):
            assert encoder_reading(angle, tick, std, 0.7) == twin(encoder_reading)(angle, tick, std, 0.7)


def test_the_cache_is_keyed_by_the_formulas_source(tmp_path, monkeypatch):
    monkeypatch.setenv('HFUZZY_NAV_CACHE', str(tmp_path))
    before = compiled_module.cache_dir()
    assert before.startswith(str(tmp_path))
    path = tmp_path / 'fake_formulas.py'
    path.write_text('x = 1\n')

    class Module:
        __file__ = str(path)
    monkeypatch.setitem(compiled_module.sys.modules, 'fake_formulas', Module)
    monkeypatch.setattr(compiled_module, 'FORMULA_MODULES',
                        compiled_module.FORMULA_MODULES + ('fake_formulas',))
    one = compiled_module.cache_dir()
    path.write_text('x = 2\n')
    assert compiled_module.cache_dir() != one != before
