"""diff_drive_sim's joint_states on wall time (no /clock): the wheel speeds it
publishes are the plant's, whatever the timer's jitter. The node is built in
this process and its tick called by hand, back to back, which is the worst
jitter a loaded machine can give (two ticks microseconds apart)."""
import pytest
from std_msgs.msg import Float64MultiArray


@pytest.fixture
def sim(ros):
    from hfuzzy_nav.ros.diff_drive_sim import DiffDriveSimNode
    from rclpy.parameter import Parameter
    node = DiffDriveSimNode(parameter_overrides=[Parameter('publish_clock', value=False)])
    sent = []
    node.js_pub.publish = sent.append       # what would go out, without DDS
    yield node, sent
    node.destroy_node()


def test_wheel_speeds_are_over_the_simulated_period_not_the_stamps(sim):
    node, sent = sim
    assert node.clock_pub is None           # the default: wall stamps
    for _ in range(150):                    # 1.5 s simulated at 6 V, called without waiting
        node.on_volts(Float64MultiArray(data=[6.0, 4.0]))
        node.on_tick()
    true_left, true_right = node.plant.wheel_speeds_radps()
    assert true_left > 1.0 and true_right > 0.5                  # the wheels turn
    left, right = sent[-1].velocity
    # One period's encoder change over the period: within a period's change of
    # speed and the encoder's quantisation, far from the ~1e2-fold error a
    # stamp gap of microseconds gives.
    assert abs(left - true_left) < 0.05 * true_left, (left, true_left)
    assert abs(right - true_right) < 0.05 * true_right, (right, true_right)
    stamps = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in sent[-10:]]
    assert stamps[-1] - stamps[0] < 0.09                          # the ticks were not 10 ms apart
