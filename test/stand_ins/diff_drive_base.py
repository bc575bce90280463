"""A stand-in for a Jazzy diff_drive_controller base: TwistStamped on cmd_vel
(0 after 0.5 s without one, as cmd_vel_timeout does), followed with a
first-order lag of `lag_s`, the pose integrated at 50 Hz and published on
`odom` best effort (odom -> base_link), stamped with the wall clock."""
import math
import sys

import rclpy
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data

PERIOD_S = 0.02
TIMEOUT_S = 0.5


class Base(Node):
    def __init__(self):
        super().__init__('diff_drive_base')
        self.lag_s = self.declare_parameter('lag_s', 0.1).value
        self.x = self.y = self.th = self.v = self.w = 0.0
        self.cmd = (0.0, 0.0)
        self.cmd_time = None
        self.create_subscription(TwistStamped, 'cmd_vel', self.on_cmd, 10)
        self.pub = self.create_publisher(Odometry, 'odom', qos_profile_sensor_data)
        self.create_timer(PERIOD_S, self.step)

    def now(self):
        return self.get_clock().now().nanoseconds * 1e-9

    def on_cmd(self, msg):
        if msg.header.frame_id not in ('', 'base_link'):
            return
        self.cmd = (msg.twist.linear.x, msg.twist.angular.z)
        self.cmd_time = self.now()

    def step(self):
        if self.cmd_time is None or self.now() - self.cmd_time > TIMEOUT_S:
            self.cmd = (0.0, 0.0)
        k = PERIOD_S / (self.lag_s + PERIOD_S)
        self.v += k * (self.cmd[0] - self.v)
        self.w += k * (self.cmd[1] - self.w)
        self.x += self.v * PERIOD_S * math.cos(self.th + 0.5 * self.w * PERIOD_S)
        self.y += self.v * PERIOD_S * math.sin(self.th + 0.5 * self.w * PERIOD_S)
        self.th += self.w * PERIOD_S
        msg = Odometry()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id, msg.child_frame_id = 'odom', 'base_link'
        msg.pose.pose.position.x, msg.pose.pose.position.y = self.x, self.y
        msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = math.sin(0.5 * self.th), math.cos(0.5 * self.th)
        msg.twist.twist.linear.x, msg.twist.twist.angular.z = self.v, self.w
        self.pub.publish(msg)


def main():
    rclpy.init(args=sys.argv)
    node = Base()
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
