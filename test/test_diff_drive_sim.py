"""diff_drive_sim on wall time (no /clock): the plant keeps the wall clock's
pace whatever the timer's jitter, and joint_states' stamps and speeds agree
with the physics. The node is built in this process with a steady clock the
test moves by hand, and its tick called directly: early, late and stalled
ticks, as a loaded machine gives them."""
import pytest
from std_msgs.msg import Float64MultiArray

PERIOD_S = 0.01      # the default publish_period_s


class SteadyClock:
    """Stands in for the `time` module diff_drive_sim reads its steady clock from."""

    def __init__(self):
        self.now_s = 1000.0

    def monotonic(self):
        return self.now_s


@pytest.fixture
def sim(ros, monkeypatch):
    from hfuzzy_nav.ros import diff_drive_sim
    from rclpy.parameter import Parameter
    steady = SteadyClock()
    monkeypatch.setattr(diff_drive_sim, 'time', steady)

    def build(publish_clock=False):
        node = diff_drive_sim.DiffDriveSimNode(
            parameter_overrides=[Parameter('publish_clock', value=publish_clock)])
        sent = {'js': [], 'applied': []}
        node.js_pub.publish = sent['js'].append          # what would go out, without DDS
        node.applied_pub.publish = sent['applied'].append
        if node.clock_pub is not None:
            node.clock_pub.publish = lambda msg: None
        built.append(node)
        return node, sent
    built = []
    yield build, steady
    for node in built:
        node.destroy_node()


def stamp_ns(msg):
    return msg.header.stamp.sec * 10 ** 9 + msg.header.stamp.nanosec


def tick_after(node, steady, gap_s, volts=(6.0, 4.0)):
    """The steady clock moved by gap_s, a tick, and the controller's reply at once."""
    steady.now_s += gap_s
    node.on_tick()
    node.on_volts(Float64MultiArray(data=list(volts)))


def test_the_plant_keeps_the_wall_clocks_pace_and_stamps_say_its_time(sim):
    build, steady = sim
    node, sent = build()
    assert node.wall_paced and node.clock_pub is None       # the default: wall time
    gaps_ms = [10, 10, 1, 19, 35, 3, 10, 10, 0.2, 24.8] * 15  # early, late, back to back
    elapsed, stamps_periods = 0.0, []
    for gap in gaps_ms:
        before = node.periods
        tick_after(node, steady, gap * 1e-3)
        elapsed += gap * 1e-3
        periods = int(elapsed / PERIOD_S + 1e-9)
        assert node.periods == periods                            # the wall's pace, whole periods
        assert abs(node.plant.state.t_s - periods * PERIOD_S) < 1e-9
        if periods > before:
            stamps_periods.append(periods)
    # One joint_states and one applied voltage per tick that advanced the plant;
    # an early tick publishes nothing.
    assert len(sent['js']) == len(sent['applied']) == len(stamps_periods) == node.ticks
    assert node.ticks < len(gaps_ms)
    # Every stamp is the start plus the plant's simulated time.
    stamps = [stamp_ns(m) for m in sent['js']]
    for stamp, periods in zip(stamps, stamps_periods):
        assert abs(stamp - stamps[0] - round((periods - stamps_periods[0]) * PERIOD_S * 1e9)) <= 1
    assert max(b - a for a, b in zip(stamps_periods, stamps_periods[1:])) >= 3
    # Speeds over the simulated period the stamps span: the plant's, not a
    # period's encoder change over a microsecond gap.
    true_left, true_right = node.plant.wheel_speeds_radps()
    assert true_left > 1.0 and true_right > 0.5
    left, right = sent['js'][-1].velocity
    assert abs(left - true_left) < 0.05 * true_left, (left, true_left)
    assert abs(right - true_right) < 0.05 * true_right, (right, true_right)
    assert node.stalls == 0


def test_a_stall_is_skipped_not_replayed_and_stamps_follow_the_wall(sim):
    build, steady = sim
    node, sent = build()
    tick_after(node, steady, 5.0)                 # a slow first spin: start-up, not a stall
    assert node.periods == 1 and node.stalls == 0
    before = stamp_ns(sent['js'][-1])
    tick_after(node, steady, 3.0)                 # the process was stopped for 3 s
    assert node.stalls == 1
    assert node.periods == 1 + round(1.0 / PERIOD_S)          # MAX_CATCH_UP_S of it simulated
    assert abs(stamp_ns(sent['js'][-1]) - before - 3 * 10 ** 9) <= 1    # the stamp is the wall's
    tick_after(node, steady, PERIOD_S)
    assert node.periods == 2 + round(1.0 / PERIOD_S)          # then one period per period again
    assert abs(stamp_ns(sent['js'][-1]) - before - round((3.0 + PERIOD_S) * 1e9)) <= 1


def test_on_sim_time_each_tick_is_one_period_whatever_the_wall(sim):
    build, steady = sim
    node, sent = build(publish_clock=True)
    assert not node.wall_paced
    for gap_s in (0.0, 0.035, 0.001, 2.0):
        tick_after(node, steady, gap_s)
    assert node.periods == node.ticks == 4 and node.stalls == 0
    last = sent['js'][-1].header.stamp
    assert (last.sec, last.nanosec) == (0, 40_000_000)


def test_late_ticks_on_wall_time_are_reported_as_falling_behind(sim):
    from diagnostic_msgs.msg import DiagnosticStatus
    build, steady = sim
    node, _ = build()
    for _ in range(100):                          # on time: 1 s at 100 Hz
        tick_after(node, steady, PERIOD_S)
    level, message, values = node.diagnostic_values()
    assert level == DiagnosticStatus.OK, message
    assert float(values['real_time_factor']) == pytest.approx(1.0, abs=0.02)
    for _ in range(33):                           # each tick 3 periods late: the plant keeps pace
        tick_after(node, steady, 3 * PERIOD_S)
    level, message, values = node.diagnostic_values()
    assert float(values['real_time_factor']) == pytest.approx(1.0, abs=0.02)
    assert level == DiagnosticStatus.WARN and 'falling behind: 33 ticks/s of 100' in message
