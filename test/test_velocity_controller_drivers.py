"""velocity_controller against real drivers: best-effort encoders, duty
cycles over the battery's bus voltage for a ros2_control forward command
controller, the encoder-rate warning, and the lifecycle a Nav2 lifecycle
manager drives (deactivating sends 0 V)."""

import pytest
from geometry_msgs.msg import Twist
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import BatteryState
from std_msgs.msg import Float64MultiArray

from ros_harness import NodeProc
from test_velocity_controller_node import MODULE, Encoders, send


def battery(volts):
    msg = BatteryState()
    msg.voltage = float(volts)
    return msg


def test_duty_cycles_follow_the_bus_voltage_from_best_effort_drivers(probe, procs):
    procs.append(NodeProc(MODULE, '-p', 'output:=duty', '-p', 'supply_voltage_V:=24.0',
                          '-p', 'max_speed_mps:=3.0'))   # 2.9 m/s saturates
    duty = probe.subscribe(Float64MultiArray, 'wheel_commands')
    cmd = probe.publisher(Twist, 'cmd_vel')
    bat = probe.publisher(BatteryState, 'battery_state', qos_profile_sensor_data)
    enc = Encoders(probe, qos=qos_profile_sensor_data)          # a best-effort driver
    try:
        probe.spin_until(lambda: len(duty) > 5, 30.0, 'wheel_commands')
        send(probe, cmd, 2.9, seconds=1.0)                      # saturates: 24 V
        assert duty[-1].data[0] == pytest.approx(1.0) and duty[-1].layout.dim[0].label == 'left_duty,right_duty'
        send(probe, cmd, 0.1, seconds=1.0)
        at_supply = list(duty[-1].data)
        for _ in range(20):
            bat.publish(battery(12.0))                          # the battery sags to half
            send(probe, cmd, 0.1, seconds=0.05)
        halved = list(duty[-1].data)
        assert 0.0 < abs(at_supply[0]) < 0.5
        assert halved[0] == pytest.approx(2.0 * at_supply[0], rel=0.2)   # same volts, half the bus
        bat.publish(battery(float('nan')))                      # unknown: dropped, keeps 12 V
        send(probe, cmd, 0.1, seconds=0.3)
        assert duty[-1].data[0] == pytest.approx(halved[0], rel=0.2)
    finally:
        enc.stop()


def test_an_encoder_rate_off_the_sample_time_warns_once(probe, procs):
    node = NodeProc(MODULE)
    procs.append(node)
    volts = probe.subscribe(Float64MultiArray, 'wheel_voltages')
    cmd = probe.publisher(Twist, 'cmd_vel')
    enc = Encoders(probe, period_s=0.02)                        # 50 Hz against 100 Hz
    try:
        probe.spin_until(lambda: len(volts) > 5, 30.0, 'wheel_voltages')
        send(probe, cmd, 0.3, seconds=2.0)
    finally:
        enc.stop()
    log = node.output()
    assert log.count('more than 20% off sample_time_s') == 1, log[-2000:]


def call(probe, client, request, timeout=10.0):
    assert client.wait_for_service(timeout_sec=timeout)
    future = client.call_async(request)
    probe.spin_until(future.done, timeout, 'the service')
    return future.result()


def transition(probe, client, tid):
    return call(probe, client, ChangeState.Request(transition=Transition(id=tid))).success


def test_managed_it_waits_for_activation_and_deactivating_sends_0_V(probe, procs):
    procs.append(NodeProc(MODULE, '-p', 'managed:=true'))
    volts = probe.subscribe(Float64MultiArray, 'wheel_voltages')
    cmd = probe.publisher(Twist, 'cmd_vel')
    change = probe.node.create_client(ChangeState, 'velocity_controller/change_state')
    state = probe.node.create_client(GetState, 'velocity_controller/get_state')
    enc = Encoders(probe)
    try:
        assert call(probe, state, GetState.Request()).current_state.label == 'unconfigured'
        send(probe, cmd, 0.5, seconds=0.5)
        assert not volts                                       # unconfigured: silent
        assert transition(probe, change, Transition.TRANSITION_CONFIGURE)
        send(probe, cmd, 0.5, seconds=0.3)
        assert not volts                                       # inactive: silent
        assert transition(probe, change, Transition.TRANSITION_ACTIVATE)
        assert call(probe, state, GetState.Request()).current_state.label == 'active'
        send(probe, cmd, 0.5, seconds=0.5)
        assert volts and volts[-1].data[0] > 1.0               # driving
        assert transition(probe, change, Transition.TRANSITION_DEACTIVATE)
        probe.spin_for(0.2)
        assert list(volts[-1].data) == [0.0, 0.0]
        count = len(volts)
        send(probe, cmd, 0.5, seconds=0.3)
        assert len(volts) == count                             # and silent after
    finally:
        enc.stop()


def test_a_lifecycle_shutdown_stops_the_output(probe, procs):
    procs.append(NodeProc(MODULE, '-p', 'managed:=true'))
    volts = probe.subscribe(Float64MultiArray, 'wheel_voltages')
    cmd = probe.publisher(Twist, 'cmd_vel')
    change = probe.node.create_client(ChangeState, 'velocity_controller/change_state')
    enc = Encoders(probe)
    try:
        assert transition(probe, change, Transition.TRANSITION_CONFIGURE)
        assert transition(probe, change, Transition.TRANSITION_ACTIVATE)
        send(probe, cmd, 0.5, seconds=0.5)
        assert volts and volts[-1].data[0] > 1.0
        assert transition(probe, change, Transition.TRANSITION_ACTIVE_SHUTDOWN)
        probe.spin_for(0.2)
        assert list(volts[-1].data) == [0.0, 0.0]
        count = len(volts)
        send(probe, cmd, 0.5, seconds=0.3)
        assert len(volts) == count                   # finalized: silent
    finally:
        enc.stop()
