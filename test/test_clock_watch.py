"""core/clock_watch.py: a stopped clock is seen by steady time, a jump once."""
import pytest

from hfuzzy_nav.core.clock_watch import (BACK, FORWARD, OK, STALLED, ClockWatch, InputAge)


def run(watch, samples):
    return [watch.sample(ros, steady) for ros, steady in samples]


def test_a_clock_that_advances_is_ok_at_any_speed_up_to_the_sims_bound():
    watch = ClockWatch(stall_after_s=0.5, max_jump_s=1.0)
    real = [(100.0 + 0.01 * k, 5.0 + 0.01 * k) for k in range(200)]
    assert set(run(watch, real)) == {OK}
    fast = ClockWatch()   # sim time at 50x: 0.5 s of sim per 10 ms
    assert set(run(fast, [(0.5 * k + 1.0, 0.01 * k) for k in range(100)])) == {OK}


def test_a_stopped_clock_is_stalled_after_stall_after_s_of_steady_time():
    watch = ClockWatch(stall_after_s=0.5)
    run(watch, [(10.0 + 0.01 * k, 0.01 * k) for k in range(10)])
    stopped = run(watch, [(10.09, 0.1 + 0.05 * k) for k in range(1, 20)])
    first = stopped.index(STALLED)
    assert set(stopped[:first]) == {OK} and set(stopped[first:]) == {STALLED}
    assert 0.09 + 0.5 < 0.1 + 0.05 * (first + 1) <= 0.09 + 0.55 + 1e-9
    assert watch.stalled
    assert watch.sample(10.2, 1.2) == OK and not watch.stalled     # the clock is back


def test_sim_time_that_never_started_is_stalled_but_not_a_jump():
    watch = ClockWatch(stall_after_s=0.5)
    assert run(watch, [(0.0, 0.0), (0.0, 0.3)]) == [OK, OK]
    assert watch.sample(0.0, 0.6) == STALLED
    assert watch.sample(1234.5, 0.61) == OK           # the first /clock: no jump


def test_a_jump_back_or_far_forward_is_reported_once():
    watch = ClockWatch(max_jump_s=1.0)
    run(watch, [(50.0 + 0.01 * k, 0.01 * k) for k in range(5)])
    assert watch.sample(3.0, 0.05) == BACK                      # the source restarted
    assert watch.sample(3.01, 0.06) == OK
    assert watch.sample(3.0095, 0.07) == OK                     # under the tolerance
    assert watch.sample(3.02 + 1.0 + 100.0 * 0.01 + 0.01, 0.08) == FORWARD
    assert watch.sample(5.05, 0.09) == OK and watch.jumps == 2


def test_bounds_are_checked():
    with pytest.raises(ValueError, match='stall_after_s'):
        ClockWatch(stall_after_s=0.0)


def test_an_input_ages_by_ros_time_and_by_steady_time_while_the_clock_is_stalled():
    age = InputAge()
    assert age.age_s(10.0, 1.0, False) is None
    age.arrived(10.0, 1.0)
    assert age.age_s(10.25, 1.5, False) == pytest.approx(0.25)     # sim at half speed
    assert age.age_s(10.0, 3.0, True) == pytest.approx(2.0)        # clock dead: steady age
    assert age.age_s(2.0, 3.0, False) == pytest.approx(8.0)        # after a jump back: stale
    age.forget()
    assert age.age_s(10.0, 3.0, False) is None
