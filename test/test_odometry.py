"""Dead reckoning, eqs 21-23, and the environmental-sensor correction."""
import math

import pytest

from hfuzzy_nav.core.dead_reckoning import DeadReckoning, body_velocity, wrap_angle

R, B = 0.125, 0.265


def test_body_velocity_from_wheel_speeds_eqs_21_22():
    assert body_velocity(4.0, 4.0, R, B) == (0.5, 0.0)
    v, w = body_velocity(-2.0, 2.0, R, B)
    assert v == 0.0 and w == pytest.approx(2.0 * R / B)


def drive_circle(integration, dt_s, radius=1.0, v=0.5, duration=2 * math.pi * 2):
    odo = DeadReckoning(R, B, integration)
    w = v / radius
    left_rate, right_rate = (v - B * w) / R, (v + B * w) / R
    n = int(round(duration / dt_s))
    for k in range(n + 1):
        odo.update(left_rate * k * dt_s, right_rate * k * dt_s, dt_s)
    t = n * dt_s
    true = (radius * math.sin(w * t), radius * (1 - math.cos(w * t)))
    return odo, math.hypot(odo.x_m - true[0], odo.y_m - true[1])


def test_exact_arc_integration_is_exact_on_a_circle():
    _, err = drive_circle('exact_arc', 0.01)
    assert err < 1e-9


def test_euler_step_of_eq_23_drifts_with_the_step():
    quarter = math.pi  # a quarter circle at 0.5 rad/s: Euler's errors do not cancel yet
    _, err10 = drive_circle('euler', 0.01, duration=quarter)
    _, err20 = drive_circle('euler', 0.02, duration=quarter)
    _, exact = drive_circle('exact_arc', 0.02, duration=quarter)
    assert 1e-3 < err10 < err20 and exact < 1e-9  # first order: larger step, larger drift


def test_first_reading_only_sets_the_reference():
    odo = DeadReckoning(R, B)
    odo.update(100.0, 100.0, 0.01)
    assert (odo.x_m, odo.y_m, odo.v_mps) == (0.0, 0.0, 0.0)


def test_correction_replaces_or_blends_the_estimate():
    odo = DeadReckoning(R, B, x_m=1.0, y_m=1.0, theta_rad=3.0)
    odo.correct(2.0, 0.0, -3.0, gain=0.5)
    assert (odo.x_m, odo.y_m) == (1.5, 0.5)
    # The heading blends the short way round, across +-pi.
    assert abs(wrap_angle(odo.theta_rad - math.pi)) < 1e-12
    odo.correct(0.0, 0.0, 0.1)
    assert (odo.x_m, odo.y_m, odo.theta_rad) == pytest.approx((0.0, 0.0, 0.1))
    with pytest.raises(ValueError):
        odo.correct(0, 0, 0, gain=0.0)


def test_wrap_angle_range():
    assert wrap_angle(math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-math.pi) == pytest.approx(math.pi)
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)


def test_wheel_rates_differentiate_successive_readings_and_skip_repeats():
    from hfuzzy_nav.core.dead_reckoning import WheelRates
    rates = WheelRates()
    assert rates.update(1.0, 2.0, 0.01) is None          # the first reading only sets the angles
    assert rates.update(1.04, 2.02, 0.01) == pytest.approx((4.0, 2.0))
    assert rates.update(1.05, 2.03, 0.0) is None         # a repeated stamp gives no speed
    assert rates.update(1.06, 2.04, 0.01) == pytest.approx((1.0, 1.0))


def test_the_encoder_gate_skips_glitches_and_future_stamps_and_recovers():
    from hfuzzy_nav.core.dead_reckoning import EncoderGate
    gate = EncoderGate(max_wheel_speed_radps=200.0, max_gap_s=1.0, restart_after=3)
    assert gate.check(0.00, 0.0, 0.0)[0] == 'restart'
    assert gate.check(0.01, 0.04, 0.04)[:2] == ('use', pytest.approx(0.01))
    verdict, _, reason = gate.check(0.02, 1e6, 0.08)
    assert verdict == 'skip' and 'wheel speed' in reason           # a 1e6 rad jump
    assert gate.check(0.03, 0.12, 0.12)[:2] == ('use', pytest.approx(0.02))   # recovers at once
    assert gate.check(1000.0, 0.16, 0.16, now_s=0.04)[0] == 'skip'  # stamped in the future
    assert gate.check(0.04, 0.16, 0.16, now_s=0.04)[0] == 'use'
    assert gate.check(0.05, math.nan, 0.2)[0] == 'skip'
    for t in (0.01, 0.02):                                           # stamps going back
        assert gate.check(t, 0.2, 0.2)[0] == 'skip'
    assert gate.check(0.03, 0.2, 0.2)[0] == 'restart'                # the source restarted


def test_a_gap_of_any_length_is_bridged_and_only_an_impossible_one_refused():
    from hfuzzy_nav.core.dead_reckoning import EncoderGate
    gate = EncoderGate(max_wheel_speed_radps=200.0, max_gap_s=1.0, restart_after=3)
    gate.check(0.0, 0.0, 0.0, now_s=0.0)
    # 10 s stalled, the wheels turned 100 rad meanwhile (10 rad/s): bridged
    verdict, dt, reason = gate.check(10.0, 100.0, 90.0, now_s=10.001)
    assert (verdict, dt) == ('bridge', pytest.approx(10.0)) and '10 s' in reason
    # 3 s more and 3000 rad: 1000 rad/s over the gap, impossible
    assert gate.check(13.1, 3100.0, 90.0, now_s=13.1)[0] == 'skip'


def test_readings_that_arrive_late_and_then_the_live_ones_are_judged_by_the_clock():
    """A stopped process finds the oldest readings of its stall in its socket, then
    the live ones: judged by what the clock says passed, all of them pass."""
    from hfuzzy_nav.core.dead_reckoning import EncoderGate
    gate = EncoderGate(max_wheel_speed_radps=200.0, max_gap_s=1.0)
    gate.check(0.0, 0.0, 0.0, now_s=0.0)
    verdicts = [gate.check(0.01 * k, 0.1 * k, 0.1 * k, now_s=10.0)[0] for k in range(1, 30)]
    assert set(verdicts) == {'use'}
    assert gate.check(10.0, 100.0, 100.0, now_s=10.0)[0] == 'bridge'


def test_a_forged_long_interval_cannot_excuse_a_jump():
    """The stamps claim 0.94 s passed since the last reading, but the clock says
    10 ms: the travel is judged over STEP_WINDOW_S."""
    from hfuzzy_nav.core.dead_reckoning import EncoderGate
    gate = EncoderGate(max_wheel_speed_radps=200.0, max_gap_s=1.0)
    gate.check(0.0, 0.0, 0.0, now_s=0.0)
    assert gate.check(0.94, 150.0, 0.0, now_s=0.01)[0] == 'skip'
    assert gate.check(0.94, 150.0, 0.0)[0] == 'skip'                 # and without a clock
    assert gate.check(0.01, 0.04, 0.04, now_s=0.02)[0] == 'use'


def test_a_step_longer_than_a_rate_is_an_arc_and_a_normal_one_is_not():
    """Under max_gap_s, a 0.5 s step (a stall whose readings were lost) is
    integrated as an exact arc, as a gap is; a 10 ms step by the integration
    chosen."""
    from hfuzzy_nav.core.dead_reckoning import EncoderGate
    gate = EncoderGate(max_wheel_speed_radps=200.0, max_gap_s=1.0)
    gate.check(0.0, 0.0, 0.0, now_s=0.0)
    verdict, dt, _ = gate.check(0.01, 0.04, 0.06, now_s=0.01)
    assert verdict == 'use' and not gate.as_arc(verdict, dt)
    verdict, dt, _ = gate.check(0.51, 2.04, 3.06, now_s=0.51)
    assert verdict == 'use' and gate.as_arc(verdict, dt)
    verdict, dt, _ = gate.check(2.51, 10.04, 15.06, now_s=2.51)
    assert verdict == 'bridge' and gate.as_arc(verdict, dt)
    assert not gate.as_arc('skip', 0.5) and not gate.as_arc('restart', 0.0)


def test_a_bridged_gap_moves_the_pose_along_the_exact_arc():
    """Euler odometry, a 2 s gap on a circle: the bridge takes the arc, so the pose
    lands where 200 small steps would have put it, not along the first heading."""
    r, b = 0.1, 0.25
    fine = DeadReckoning(r, b, 'euler')
    gap = DeadReckoning(r, b, 'euler')
    left_radps, right_radps = 4.0, 6.0
    fine.update(0.0, 0.0, 0.0)
    gap.update(0.0, 0.0, 0.0)
    for k in range(1, 201):
        fine.update(left_radps * 0.01 * k, right_radps * 0.01 * k, 0.01)
    gap.update(left_radps * 2.0, right_radps * 2.0, 2.0, exact_arc=True)
    exact = DeadReckoning(r, b, 'exact_arc')
    exact.update(0.0, 0.0, 0.0)
    exact.update(left_radps * 2.0, right_radps * 2.0, 2.0)
    assert (gap.x_m, gap.y_m, gap.theta_rad) == (exact.x_m, exact.y_m, exact.theta_rad)
    assert math.hypot(gap.x_m - fine.x_m, gap.y_m - fine.y_m) < 0.005   # Euler's own drift
    euler_jump = DeadReckoning(r, b, 'euler')
    euler_jump.update(0.0, 0.0, 0.0)
    euler_jump.update(left_radps * 2.0, right_radps * 2.0, 2.0)
    assert math.hypot(euler_jump.x_m - exact.x_m, euler_jump.y_m - exact.y_m) > 0.05


def test_the_chord_factor_is_sin_h_over_h_to_an_ulp_on_both_sides_of_its_series():
    from hfuzzy_nav.core.dead_reckoning import chord_factor
    assert chord_factor(0.0) == 1.0 and chord_factor(-0.0) == 1.0
    for h in [k * 1e-4 for k in range(-300, 301) if k] + [5e-324, 1e-300, 0.3, -2.0, 3.1]:
        want = math.sin(h) / h
        assert abs(chord_factor(h) - want) <= 2.3e-16 * abs(want), h
    # no step where the series hands over to the sine
    below, above = chord_factor(math.nextafter(0.01, 0.0)), chord_factor(0.01)
    assert abs(below - above) < 1e-15
