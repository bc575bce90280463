"""Safe among other nodes and clocks, over DDS: a twin publisher on the
encoders stops the wheels and a dead driver behind it stays stopped (on wall
and on sim time); a second cmd_vel publisher stops them; a
stopped sim clock cannot keep a command fresh; a jump of
the clock drops the command; odometry bridges a stall of any length."""
import math
import os
import signal
import time

import pytest
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from ros_harness import NodeProc

SIM = 'hfuzzy_nav.ros.diff_drive_sim'
CONTROLLER = 'hfuzzy_nav.ros.velocity_controller'
ODOMETRY = 'hfuzzy_nav.ros.odometry'


class Log:
    """Messages of a topic with their arrival on the steady clock."""

    def __init__(self, probe, kind, topic, qos=None):
        from hfuzzy_nav.ros.qos import CONTROL_QOS
        self.items = []
        probe.node.create_subscription(kind, topic, lambda m: self.items.append(
            (time.monotonic(), m)), qos or CONTROL_QOS)

    def since(self, t):
        return [m for s, m in self.items if s >= t]


def drive(probe, cmd, seconds, v=0.4, w=0.0, also=None):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        msg = Twist()
        msg.linear.x, msg.angular.z = v, w
        cmd.publish(msg)
        if also:
            also()
        probe.spin_for(0.01)


def nonzero(volts):
    return [m for m in volts if any(abs(u) > 0.0 for u in m.data)]


def driving(probe, procs, sim_time):
    """The plant and the controller started and driving (checked), with
    commands for 0.5 s since the first nonzero output: (plant, controller,
    wheel_voltages Log, joint_states Log, cmd_vel publisher)."""
    from hfuzzy_nav.ros.qos import SENSOR_QOS
    procs.append(NodeProc(SIM, '-p', f'publish_clock:={str(sim_time).lower()}'))
    procs.append(NodeProc(CONTROLLER, '-p', f'use_sim_time:={str(sim_time).lower()}'))
    volts = Log(probe, Float64MultiArray, 'wheel_voltages')
    joints = Log(probe, JointState, 'joint_states', SENSOR_QOS)
    cmd = probe.publisher(Twist, 'cmd_vel')
    probe.spin_until(lambda: joints.items and volts.items, 30.0, 'the plant and the controller')
    probe.matched(cmd, 1)
    deadline = time.monotonic() + 30.0
    while not nonzero(volts.since(time.monotonic() - 0.3)):
        assert time.monotonic() < deadline, 'not driving before the fault'
        drive(probe, cmd, 0.1)
    drive(probe, cmd, 0.5)
    assert nonzero(volts.since(time.monotonic() - 0.3)), 'not driving before the fault'
    return procs[-2], procs[-1], volts, joints, cmd


@pytest.mark.parametrize('sim_time', [False, True], ids=['wall_time', 'sim_time'])
def test_a_twin_encoder_publisher_stops_the_wheels_and_a_dead_driver_stays_stopped(
        probe, procs, sim_time):
    from hfuzzy_nav.ros.qos import SENSOR_QOS
    plant, controller, volts, joints, cmd = driving(probe, procs, sim_time)

    twin = probe.publisher(JointState, 'joint_states', SENSOR_QOS)

    def republish():          # the last encoder angles, as a stale driver's twin would
        twin.publish(joints.items[-1][1])
    probe.matched(twin, 2, also=republish)      # the probe's own Log and the controller
    t_twin = time.monotonic()
    drive(probe, cmd, 1.0, also=republish)
    after_twin = volts.since(t_twin)
    # From when on only 0 V came (a single zero before that can be a late encoder
    # reading on a loaded machine, not the fault).
    window = [(s, m) for s, m in volts.items if s >= t_twin]
    first_zero = next(s for k, (s, _) in enumerate(window)
                      if not any(any(m.data) for _, m in window[k:]))
    print(f'\n{"sim" if sim_time else "wall"} time: 0 V {first_zero - t_twin:.3f} s after the twin '
          'started')
    assert first_zero - t_twin < 1.0, 'the twin was not noticed within a second'
    assert window[-1][0] - first_zero > 0.4, 'not held at 0 V while two publish joint_states'

    os.kill(plant.pid, signal.SIGKILL)
    plant.proc.wait(5)
    t_kill = time.monotonic()
    drive(probe, cmd, 2.0, also=republish)      # the twin goes on, alone
    driven = [s for s, m in volts.items if s >= t_kill and any(m.data)]
    print(f'after the plant died: {len(driven)} nonzero outputs, '
          f'{len(volts.since(t_kill))} outputs in 2 s')
    assert volts.since(t_kill), 'the controller fell silent'
    assert not nonzero(volts.since(t_kill)), 'the wheels were driven behind the twin'
    assert after_twin
    log = controller.output()
    assert '2 publishers on /joint_states' in log


def test_a_second_cmd_vel_publisher_stops_the_wheels(probe, procs):
    """A rogue publisher floods cmd_vel (it pushed a run 4 m off its path, with
    no warning, before publishers were counted): 0 V within a second, held
    while both publish, the topic named in the log. (Once it has gone the
    robot may drive again or stay stopped until reset: SourceLock's docstring.)"""
    _, controller, volts, _, cmd = driving(probe, procs, sim_time=False)
    rogue = probe.publisher(Twist, 'cmd_vel')

    def flood():
        msg = Twist()
        msg.linear.x, msg.angular.z = 0.5, 1.5
        for _ in range(10):
            rogue.publish(msg)
    probe.matched(rogue, 1, also=flood)      # the controller
    t_rogue = time.monotonic()
    drive(probe, cmd, 1.5, also=flood)
    window = [(s, m) for s, m in volts.items if s >= t_rogue]
    zeros = [s for k, (s, _) in enumerate(window)
             if not any(any(m.data) for _, m in window[k:])]
    assert zeros, 'never held at 0 V while two publish cmd_vel'
    print(f'\n0 V {zeros[0] - t_rogue:.3f} s after a second cmd_vel publisher started')
    assert zeros[0] - t_rogue < 1.0, 'the second commander was not noticed within a second'
    assert window[-1][0] - zeros[0] > 0.4, 'not held at 0 V while two publish cmd_vel'
    assert '2 publishers on /cmd_vel' in controller.output()
    probe.node.destroy_publisher(rogue)


def test_a_stopped_sim_clock_cannot_keep_a_command_fresh(probe, procs):
    """The plant (the clock) dies and the commands stop; a twin started afterwards
    keeps the encoders coming. On sim time no ROS-clock age grows: the command
    ages by the steady clock, and the wheels go to 0 V within its timeout."""
    from hfuzzy_nav.ros.qos import SENSOR_QOS
    plant, _, volts, joints, _ = driving(probe, procs, True)
    last = joints.items[-1][1]
    os.kill(plant.pid, signal.SIGKILL)
    plant.proc.wait(5)
    t_kill = time.monotonic()
    twin = probe.publisher(JointState, 'joint_states', SENSOR_QOS)
    probe.matched(twin, 2, also=lambda: twin.publish(last))
    end = max(t_kill + 2.0, time.monotonic() + 1.5)
    while time.monotonic() < end:
        twin.publish(last)
        probe.spin_for(0.01)
    driven = [s for s, m in volts.items if s >= t_kill and any(m.data)]
    print(f'\nclock stopped: last nonzero output '
          f'{(driven[-1] - t_kill) if driven else 0.0:.3f} s after the plant died')
    assert not driven or driven[-1] - t_kill <= 0.6, (
        f'driven {driven[-1] - t_kill:.2f} s after the clock stopped')
    assert volts.since(t_kill + 1.0) and not nonzero(volts.since(t_kill + 1.0))


def test_a_clock_jumping_back_drops_the_command(probe, procs):
    """The controller on sim time from the probe's /clock; when the clock jumps
    back (the simulation restarted) the wheels stop until a new command comes."""
    from builtin_interfaces.msg import Time
    from rosgraph_msgs.msg import Clock as ClockMsg
    from hfuzzy_nav.ros.qos import CLOCK_QOS, SENSOR_QOS
    procs.append(NodeProc(CONTROLLER, '-p', 'use_sim_time:=true'))
    controller = procs[-1]
    clock = probe.publisher(ClockMsg, '/clock', CLOCK_QOS)
    joints = probe.publisher(JointState, 'joint_states', SENSOR_QOS)
    cmd = probe.publisher(Twist, 'cmd_vel')
    volts = Log(probe, Float64MultiArray, 'wheel_voltages')
    sim = {'t': 100.0}

    def tick(with_command):
        sim['t'] += 0.01
        stamp = Time(sec=int(sim['t']), nanosec=int(round((sim['t'] % 1.0) * 1e9)) % 1_000_000_000)
        clock.publish(ClockMsg(clock=stamp))
        msg = JointState()
        msg.header.stamp = stamp
        msg.name = ['left_wheel_joint', 'right_wheel_joint']
        msg.position = [2.0 * sim['t'], 2.0 * sim['t']]
        msg.velocity = [2.0, 2.0]
        joints.publish(msg)
        if with_command:
            c = Twist()
            c.linear.x = 0.4
            cmd.publish(c)
        probe.spin_for(0.01)

    deadline = time.monotonic() + 30.0
    while not nonzero(volts.since(time.monotonic() - 0.2)):
        assert time.monotonic() < deadline, 'never driven'
        tick(True)
    # one last command, then the jump: sim time 100 s -> 3 s
    tick(True)
    sim['t'] = 3.0
    t_jump = time.monotonic()
    for _ in range(50):
        tick(False)
    assert volts.since(t_jump + 0.1) and not nonzero(volts.since(t_jump + 0.1))
    assert 'the clock jumped back' in controller.output()
    for _ in range(30):        # a new command drives again
        tick(True)
    assert nonzero(volts.since(time.monotonic() - 0.1))


def pose_error(odom, truth):
    a, b = odom.pose.pose.position, truth.pose.pose.position
    return math.hypot(a.x - b.x, a.y - b.y)


@pytest.mark.parametrize('stall_s', [1.5, 10.0])
def test_odometry_bridges_a_stall_of_any_length(probe, procs, stall_s):
    """The plant drives a circle at constant voltages; odometry is stopped
    (SIGSTOP) for stall_s, then continued. Its error against the ground truth
    grows by under 0.02 m across the stall (the fault-free drift is mm)."""
    from hfuzzy_nav.ros.qos import SENSOR_QOS
    # A long command timeout: a late voltage message (a loaded machine) must not
    # change the motion across the stall, which the bridge takes as one arc.
    procs.append(NodeProc(SIM, '-p', 'publish_clock:=false', '-p', 'command_timeout_s:=5.0'))
    procs.append(NodeProc(ODOMETRY, '-p', 'publish_tf:=false'))
    odometry = procs[-1]
    volts = probe.publisher(Float64MultiArray, 'wheel_voltages')
    odom = Log(probe, Odometry, 'odom')
    truth = Log(probe, Odometry, 'ground_truth/odom', SENSOR_QOS)

    def push(seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            volts.publish(Float64MultiArray(data=[5.0, 7.0]))
            probe.spin_for(0.02)

    probe.spin_until(lambda: odom.items and truth.items, 30.0, 'odom and ground truth')
    push(2.0)

    def error_now():
        probe.spin_for(0.1)
        o = odom.items[-1][1]
        stamp = o.header.stamp.sec + o.header.stamp.nanosec * 1e-9
        best = min(truth.items[-300:], key=lambda it: abs(
            it[1].header.stamp.sec + it[1].header.stamp.nanosec * 1e-9 - stamp))
        return pose_error(o, best[1])

    before = error_now()
    os.kill(odometry.pid, signal.SIGSTOP)
    try:
        push(stall_s)
    finally:
        os.kill(odometry.pid, signal.SIGCONT)
    push(1.0)
    after = error_now()
    print(f'\nstall {stall_s} s: odometry off the truth {before:.4f} m before, {after:.4f} m after')
    assert after - before <= 0.02, f'odometry {after:.3f} m off the truth after the stall ' \
                                   f'({before:.3f} m before)'
    if stall_s > 2.0:      # a shorter stall may leave under max_gap_s (1 s) unread, queued
        assert 'bridged' in odometry.output()


def test_a_second_launch_on_the_same_domain_is_refused(probe, procs, tmp_path):
    """A run's node names already on the domain: the second launch starts
    nothing and says so in one line, naming the domain. A plant killed outright
    before (its name lingers in discovery, a ghost, as after the tests above)
    must not hide the live run of the same names."""
    from ros_harness import start_cli, wait_cli
    procs.append(NodeProc(SIM, '-p', 'publish_clock:=false'))
    probe.spin_until(lambda: ('diff_drive_sim', '/') in
                     probe.node.get_node_names_and_namespaces(), 30.0, 'the plant')
    os.kill(procs[-1].pid, signal.SIGKILL)
    first = start_cli('launch', 's_curve', '--duration', '30', '--log-dir', tmp_path / 'first')
    try:
        probe.spin_until(lambda: ('fuzzy_steering', '/') in
                         probe.node.get_node_names_and_namespaces(), 60.0, 'the first run')
        second = start_cli('launch', 's_curve', '--duration', '5', '--log-dir',
                           tmp_path / 'second')
        assert wait_cli(probe, second, 60.0) == 2
        err = second.stderr.read().decode().strip().splitlines()
        domain = os.environ['ROS_DOMAIN_ID']
        assert len(err) == 1 and err[0].startswith(
            f'hfuzzy-nav: error: ROS domain {domain} already runs /'), err
        assert '--namespace' in err[0]
        assert first.poll() is None, 'the first run was disturbed'
    finally:
        first.send_signal(signal.SIGINT)
        first.wait(30)
