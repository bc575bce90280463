"""The excitation node over DDS, each in its own process: stale encoders, a
speed above the limit and SIGINT each bring the wheels to 0 V within 0.2 s;
the profile ends with 0 V and the node exits 0; `hfuzzy-nav excite --sim`
records a bag of the run."""
import signal
import threading
import time

from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from ros_harness import NodeProc, start_cli, wait_cli

MODULE = 'hfuzzy_nav.ros.excitation'
LIMIT_S = 0.2
WHEEL_RADIUS_M = 0.125      # config/robot.yaml


class Encoders:
    """joint_states at 100 Hz from a thread; `wheel_radps` can change, `stop()` ends them."""

    def __init__(self, probe, wheel_radps=0.5, period_s=0.01):
        self.pub = probe.publisher(JointState, 'joint_states')
        self.clock = probe.node.get_clock()
        self.wheel_radps = wheel_radps
        self.turn_radps = 0.0            # right minus left, halved
        self.period_s = period_s
        self.running = True
        self.thread = threading.Thread(target=self.loop, daemon=True)
        self.thread.start()

    def loop(self):
        while self.running:
            msg = JointState()
            msg.header.stamp = self.clock.now().to_msg()
            msg.name = ['left_wheel_joint', 'right_wheel_joint']
            msg.position = [0.0, 0.0]
            msg.velocity = [self.wheel_radps - self.turn_radps, self.wheel_radps + self.turn_radps]
            self.pub.publish(msg)
            time.sleep(self.period_s)

    def stop(self):
        self.running = False
        self.thread.join()


class Volts:
    """wheel_voltages with their arrival times (steady clock)."""

    def __init__(self, probe):
        self.items = []
        probe.node.create_subscription(Float64MultiArray, 'wheel_voltages',
                                       lambda m: self.items.append((time.monotonic(), list(m.data),
                                                                    m.layout.dim[0].label)), 10)

    def nonzero(self):
        return [t for t, d, _ in self.items if d != [0.0, 0.0]]

    def first_zero_after(self, t0):
        """Arrival time of the first 0 V after t0 that no nonzero follows."""
        last_nonzero = max([t for t in self.nonzero()] + [t0])
        zeros = [t for t, d, _ in self.items if d == [0.0, 0.0] and t >= last_nonzero]
        return zeros[0] if zeros else None


def start_node(probe, procs, *args):
    procs.append(NodeProc(MODULE, '-p', 'profile:=steps', '-p', 'amplitude_V:=6.0',
                          '-p', 'hold_s:=0.5', *args))
    volts = Volts(probe)
    enc = Encoders(probe)
    probe.spin_until(lambda: len(volts.nonzero()) > 20, 40.0, 'the profile to drive the wheels')
    return procs[-1], volts, enc


def report(what, latency_s):
    print(f'\n{what}: 0 V {latency_s * 1e3:.1f} ms after')
    assert latency_s <= LIMIT_S, f'{what}: {latency_s * 1e3:.1f} ms'


def test_excitation_stops_on_stale_encoders(probe, procs):
    _, volts, enc = start_node(probe, procs, '-p', 'duration_s:=30.0')
    assert all(label == 'left_V,right_V' for _, _, label in volts.items)
    enc.stop()
    t0 = time.monotonic()
    probe.spin_for(0.6)
    assert volts.items[-1][1] == [0.0, 0.0]
    report('stale joint_states', volts.first_zero_after(t0) - t0)


def test_excitation_trips_on_a_speed_above_the_limit_and_stays_at_zero(probe, procs):
    node, volts, enc = start_node(probe, procs, '-p', 'duration_s:=30.0', '-p', 'max_speed_mps:=0.5')
    try:
        t0 = time.monotonic()
        enc.wheel_radps = 2.0 * 0.5 / WHEEL_RADIUS_M       # v = 1 m/s, twice the limit
        probe.spin_for(0.5)
        report('|v| above max_speed_mps', volts.first_zero_after(t0) - t0)
        enc.wheel_radps = 0.5                               # back within the limit: still latched
        n = len(volts.items)
        probe.spin_for(1.0)
        assert len(volts.items) - n > 50
        assert all(d == [0.0, 0.0] for _, d, _ in volts.items[n:])
        assert 'above max_speed_mps' in node.output()
    finally:
        enc.stop()


def test_excitation_trips_on_a_turn_above_the_limit(probe, procs):
    node, volts, enc = start_node(probe, procs, '-p', 'duration_s:=30.0', '-p', 'max_turn_radps:=1.0')
    try:
        t0 = time.monotonic()
        enc.turn_radps = 4.0      # w = 0.125 * 4 / 0.265 = 1.9 rad/s; v stays 0.06 m/s
        probe.spin_for(0.5)
        report('|w| above max_turn_radps', volts.first_zero_after(t0) - t0)
        assert 'above max_turn_radps' in node.output()
    finally:
        enc.stop()


def test_sigint_sends_zero_before_the_node_exits(probe, procs):
    node, volts, enc = start_node(probe, procs, '-p', 'duration_s:=30.0')
    try:
        t0 = time.monotonic()
        node.proc.send_signal(signal.SIGINT)
        time.sleep(0.02)
        if node.proc.poll() is None:
            node.proc.send_signal(signal.SIGINT)   # Ctrl-C under ros2 launch: two of them
        probe.spin_until(lambda: volts.first_zero_after(t0) is not None, 5.0, 'a 0 V message')
        probe.spin_until(lambda: node.proc.poll() is not None, 10.0, 'the node to exit')
        probe.spin_for(0.2)
        assert volts.items[-1][1] == [0.0, 0.0]
        report('SIGINT', volts.first_zero_after(t0) - t0)
        assert node.proc.returncode == 0 and 'Traceback' not in node.output(), node.output()
    finally:
        enc.stop()


def test_sigterm_sends_zero_too(probe, procs):
    node, volts, enc = start_node(probe, procs, '-p', 'duration_s:=30.0')
    try:
        t0 = time.monotonic()
        node.proc.send_signal(signal.SIGTERM)
        probe.spin_until(lambda: node.proc.poll() is not None, 10.0, 'the node to exit')
        probe.spin_for(0.2)
        assert volts.items[-1][1] == [0.0, 0.0]
        report('SIGTERM', volts.first_zero_after(t0) - t0)
    finally:
        enc.stop()


def test_the_profile_runs_ends_at_zero_and_the_node_exits_0(probe, procs):
    node, volts, enc = start_node(probe, procs, '-p', 'duration_s:=2.0')
    try:
        probe.spin_until(lambda: node.proc.poll() is not None, 20.0, 'the node to exit')
        probe.spin_for(0.2)
        assert node.proc.returncode == 0, node.output()
        assert volts.items[-1][1] == [0.0, 0.0]
        driving = volts.nonzero()
        span = driving[-1] - driving[0]
        print(f'\nprofile: {len(driving)} nonzero messages over {span:.2f} s')
        assert 1.8 < span < 2.2 and 120 <= len(driving) <= 210   # 100 Hz, slack for a loaded box
        lefts = {round(d[0], 9) for _, d, _ in volts.items}
        rights = {round(d[1], 9) for _, d, _ in volts.items}
        assert max(map(abs, lefts | rights)) <= 6.0
        assert {3.6, -2.4}.issubset(lefts) and {2.4}.issubset(rights)   # common, then differential
    finally:
        enc.stop()


def test_no_encoders_no_voltage(probe, procs):
    procs.append(NodeProc(MODULE, '-p', 'duration_s:=5.0'))
    volts = Volts(probe)
    probe.spin_until(lambda: len(volts.items) > 30, 40.0, 'wheel_voltages')
    assert all(d == [0.0, 0.0] for _, d, _ in volts.items)


def test_an_amplitude_above_the_supply_is_refused(procs):
    node = NodeProc(MODULE, '-p', 'amplitude_V:=24.0', '-p', 'supply_voltage_V:=12.0')
    procs.append(node)
    assert node.wait(60) == 2
    assert 'amplitude_V: 24 V is above supply_voltage_V 12 V' in node.output()


def test_excite_sim_records_a_bag(probe, tmp_path):
    from hfuzzy_nav.bags.bag import BagReader
    bag = tmp_path / 'excite'
    proc = start_cli('excite', '--sim', '--duration', '3', '--profile', 'prbs', '--record', bag)
    code = wait_cli(probe, proc, timeout=90.0)
    out, err = proc.stdout.read().decode(), proc.stderr.read().decode()
    print(out)
    assert code == 0, err
    counts = BagReader(bag).counts()
    print(counts)
    # 3 s at 100 Hz, plus the wait for the excitation node and the 0 V at the end
    # (620 joint_states on a loaded 2-core box, measured); timers slip, so the
    # bounds are loose: the point is that all three streams were recorded.
    for topic in ('wheel_voltages_applied', 'joint_states', 'wheel_voltages'):
        assert 180 <= counts[f'/{topic}'] <= 1500, counts
    assert 'joint_states' in out
    # As rosbag2 records on wall time: the log time is the DDS receipt, the
    # publish time the sender's stamp, on the same host clock: never after it.
    messages = list(BagReader(bag).messages())
    assert all(0 < m.publish_time_ns <= m.log_time_ns for m in messages)
    assert sum(m.publish_time_ns != m.log_time_ns for m in messages) > 0.9 * len(messages)


def test_a_tripped_run_ends_by_itself_with_status_3(probe, procs):
    node, volts, enc = start_node(probe, procs, '-p', 'duration_s:=1.5')
    try:
        enc.wheel_radps = 2.0 / WHEEL_RADIUS_M       # v = 2 m/s
        probe.spin_until(lambda: node.proc.poll() is not None, 20.0, 'the node to exit')
        assert node.proc.returncode == 3, node.output()
        assert volts.items[-1][1] == [0.0, 0.0]
    finally:
        enc.stop()
