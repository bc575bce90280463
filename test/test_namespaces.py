"""Two namespaced robots in one domain do not hear each other, clocks included."""
import time

from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from std_msgs.msg import Float64MultiArray

from ros_harness import NodeProc


def robot(ns):
    remap = ['-r', f'__ns:=/{ns}', '-r', f'/clock:=/{ns}/clock']
    return [NodeProc('hfuzzy_nav.ros.diff_drive_sim', *remap),
            NodeProc('hfuzzy_nav.ros.velocity_controller', *remap, '-p', 'use_sim_time:=true')]


def test_two_namespaced_robots_do_not_hear_each_other(probe, procs):
    for ns in ('robot1', 'robot2'):
        procs.extend(robot(ns))
    truth = {ns: probe.subscribe(Odometry, f'/{ns}/ground_truth/odom') for ns in ('robot1', 'robot2')}
    volts2 = probe.subscribe(Float64MultiArray, '/robot2/wheel_voltages')
    cmd = probe.publisher(Twist, '/robot1/cmd_vel')
    probe.spin_until(lambda: all(len(t) > 10 for t in truth.values()), 30.0, 'both plants')
    probe.spin_until(lambda: cmd.get_subscription_count() == 1, 30.0, 'robot1 controller')
    msg = Twist()
    msg.linear.x = 0.5
    end = time.monotonic() + 3.0
    while time.monotonic() < end:
        cmd.publish(msg)
        probe.spin_for(0.05)
    x1 = truth['robot1'][-1].pose.pose.position.x
    x2 = truth['robot2'][-1].pose.pose.position.x
    assert x1 > 0.3       # robot1 drove
    assert abs(x2) < 1e-9  # robot2 never moved
    assert volts2 and all(list(m.data) == [0.0, 0.0] for m in volts2)
