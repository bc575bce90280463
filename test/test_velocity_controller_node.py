"""velocity_controller over DDS: stale commands and encoders stop the wheels,
NaN inputs are dropped, a live retune changes the output, bad values are
refused with a reason."""
import math
import threading
import time

import pytest
from geometry_msgs.msg import Twist
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from ros_harness import NodeProc

MODULE = 'hfuzzy_nav.ros.velocity_controller'


class Encoders:
    """Publishes joint_states at 100 Hz from a thread: wheels turning at a
    constant speed, so the controller has a measured velocity."""

    def __init__(self, probe, wheel_radps=2.0, period_s=0.01, qos=None):
        self.pub = probe.publisher(JointState, 'joint_states', qos)
        self.period_s = period_s
        self.clock = probe.node.get_clock()
        self.rate = wheel_radps
        self.running = True
        self.t0 = time.monotonic()
        self.thread = threading.Thread(target=self.loop, daemon=True)
        self.thread.start()

    def loop(self):
        while self.running:
            t = time.monotonic() - self.t0
            msg = JointState()
            msg.header.stamp = self.clock.now().to_msg()
            msg.name = ['left_wheel_joint', 'right_wheel_joint']
            msg.position = [self.rate * t, self.rate * t]
            msg.velocity = [self.rate, self.rate]
            self.pub.publish(msg)
            time.sleep(self.period_s)

    def stop(self):
        self.running = False
        self.thread.join()


@pytest.fixture
def controller(probe, procs):
    procs.append(NodeProc(MODULE))
    volts = probe.subscribe(Float64MultiArray, 'wheel_voltages')
    cmd = probe.publisher(Twist, 'cmd_vel')
    enc = Encoders(probe)
    probe.spin_until(lambda: len(volts) > 5, 30.0, 'wheel_voltages')
    yield volts, cmd, enc
    enc.stop()


def send(probe, cmd, v, w=0.0, seconds=0.6):
    """Keep commanding (v, w) at 50 Hz for a while."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        msg = Twist()
        msg.linear.x, msg.angular.z = v, w
        cmd.publish(msg)
        probe.spin_for(0.02)


def test_velocity_controller_stops_on_stale_cmd(probe, controller):
    volts, cmd, _ = controller
    send(probe, cmd, 0.8)
    assert volts[-1].data[0] > 1.0 and volts[-1].data[1] > 1.0  # driving
    del volts[:]
    probe.spin_for(0.08)      # within cmd_vel_timeout_s = 0.3: still driving
    assert volts and volts[-1].data[0] > 1.0
    probe.spin_for(0.5)       # now stale
    assert list(volts[-1].data) == [0.0, 0.0]


def test_velocity_controller_stops_on_stale_encoders(probe, controller):
    volts, cmd, enc = controller
    send(probe, cmd, 0.8)
    assert volts[-1].data[0] > 1.0
    enc.stop()
    stop_t = time.monotonic()
    msg = Twist()
    msg.linear.x = 0.8
    while time.monotonic() - stop_t < 0.5:
        cmd.publish(msg)      # fresh commands, but no encoders
        probe.spin_for(0.02)
    assert list(volts[-1].data) == [0.0, 0.0]


def test_velocity_controller_drops_nan_commands(probe, controller):
    volts, cmd, _ = controller
    send(probe, cmd, 0.8, seconds=0.4)
    good = volts[-1].data[0]
    send(probe, cmd, math.nan, seconds=0.05)     # both within cmd_vel_timeout_s = 0.3
    send(probe, cmd, 0.8, w=math.inf, seconds=0.05)
    assert all(math.isfinite(v) for m in volts for v in m.data)
    assert volts[-1].data[0] == pytest.approx(good, abs=1.0)  # still following the last good one
    probe.spin_for(0.4)  # dropped commands do not refresh cmd_vel: now it is stale
    assert list(volts[-1].data) == [0.0, 0.0]


def test_voltages_stay_within_the_supply(probe, controller):
    volts, cmd, _ = controller
    send(probe, cmd, 0.95, w=2.9)  # within max_speed_mps and max_rate_radps, beyond the supply
    assert all(abs(v) <= 24.0 for m in volts for v in m.data)
    assert max(abs(v) for v in volts[-1].data) == pytest.approx(24.0)


def test_live_retune_changes_the_output_and_bad_values_are_refused(probe, controller):
    volts, cmd, _ = controller
    send(probe, cmd, 0.25)  # the wheels report 0.25 m/s: zero error, output is K_v v_d
    before = volts[-1].data[0]
    results = probe.set_parameters('velocity_controller',
                                   velocity_loops__linear__feedforward_gain_V_per_mps=18.2)
    assert results[0].successful, results[0].reason
    send(probe, cmd, 0.25)
    after = volts[-1].data[0]
    assert after == pytest.approx(2 * before, rel=0.05)
    bad = probe.set_parameters('velocity_controller', velocity_loops__linear__error_scale_mps=-1.0)
    assert not bad[0].successful and 'error_scale_mps' in bad[0].reason
    terms = probe.set_parameters('velocity_controller',
                                 velocity_loops__inputs__r__terms__PS=[0.7, 0.5, 1.0])
    assert not terms[0].successful and 'vertices out of order' in terms[0].reason


def test_twist_stamped_commands_when_configured(probe, procs):
    from geometry_msgs.msg import TwistStamped
    procs.append(NodeProc(MODULE, '-p', 'cmd_vel_stamped:=true'))
    volts = probe.subscribe(Float64MultiArray, 'wheel_voltages')
    cmd = probe.publisher(TwistStamped, 'cmd_vel')
    enc = Encoders(probe)
    try:
        probe.spin_until(lambda: cmd.get_subscription_count() > 0, 30.0, 'the controller')
        msg = TwistStamped()
        msg.twist.linear.x = 0.8
        end = time.monotonic() + 0.6
        while time.monotonic() < end:
            msg.header.stamp = probe.node.get_clock().now().to_msg()
            cmd.publish(msg)
            probe.spin_for(0.02)
        assert volts and volts[-1].data[0] > 1.0
    finally:
        enc.stop()


def test_absurd_commands_are_dropped_and_reported_on_diagnostics(probe, controller):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    volts, cmd, _ = controller
    diags = probe.subscribe(DiagnosticArray, '/diagnostics')
    send(probe, cmd, 0.8, seconds=0.3)
    send(probe, cmd, 1e308, seconds=0.1)   # finite, but no robot drives at 1e308 m/s
    assert all(abs(v) <= 24.0 for m in volts for v in m.data)
    probe.spin_until(lambda: any(s.level == DiagnosticStatus.WARN and 'cmd_vel' in s.message
                                 for d in diags for s in d.status), 5.0, 'a WARN on /diagnostics')
