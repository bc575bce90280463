"""path_publisher: a scenario's reference on `reference_path` (transient
local, stamped with when the robot should be at each pose). For a
velocity-mode scenario it also streams the profile on `cmd_vel_in`."""
from geometry_msgs.msg import Twist
from nav_msgs.msg import Path
from rclpy.node import Node

from ..errors import HfuzzyError
from ..params import ParamSpec
from ..reference import SampledReference
from ..ros_conversions import reference_to_path
from ..scenario import load_scenario
from .common import CONTROL_QOS, LATCHED_QOS, StartupError, declare, run

SPECS = [
    ParamSpec('scenario', 's_curve', 'built-in scenario name or path to a scenario .yaml',
              read_only=True),
    ParamSpec('start_delay_s', 1.0, "the path's first stamp is this long after publishing, s",
              low=0.0, high=600.0, read_only=True),
    ParamSpec('sample_period_s', 0.05, "spacing of the path's pose stamps, s", low=0.001,
              high=10.0, read_only=True),
    ParamSpec('frame_id', 'odom', 'frame of the path', read_only=True),
    ParamSpec('min_subscribers', 1, 'wait for this many reference_path subscribers before '
              'stamping the start (discovery can take seconds)', low=0, high=100, read_only=True),
    ParamSpec('profile_period_s', 0.01, 'period of the cmd_vel_in stream in velocity mode, s',
              low=0.001, high=1.0, read_only=True),
]


class PathPublisherNode(Node):
    node_name = 'path_publisher'

    def __init__(self):
        super().__init__(self.node_name)
        self.p = declare(self, SPECS)
        try:
            self.scenario = load_scenario(self.p['scenario'])
        except HfuzzyError as exc:
            raise StartupError(f"parameter scenario: {exc}") from None
        self.sampled = SampledReference.from_reference(self.scenario.reference,
                                                       self.p['sample_period_s'])
        self.pub = self.create_publisher(Path, 'reference_path', LATCHED_QOS)
        self.cmd_pub = self.create_publisher(Twist, 'cmd_vel_in', CONTROL_QOS)
        self.start_s = None
        self.create_timer(0.05, self.try_publish)
        self.profile_timer = None

    def now_s(self):
        return self.get_clock().now().nanoseconds * 1e-9

    def try_publish(self):
        """Publish once the clock runs (sim time starts at 0 until /clock) and the
        subscribers are matched, so the start stamp is not already past for them."""
        if self.start_s is not None:
            return
        now = self.now_s()
        if now <= 0.0 or self.pub.get_subscription_count() < self.p['min_subscribers']:
            return
        self.start_s = now + self.p['start_delay_s']
        self.pub.publish(reference_to_path(self.sampled, self.start_s, self.p['frame_id']))
        self.get_logger().info(f'published {self.scenario.name}: {len(self.sampled.t)} poses, '
                               f'starting at t={self.start_s:.3f} s')
        if self.scenario.mode == 'velocity':
            self.profile_timer = self.create_timer(self.p['profile_period_s'], self.stream_profile)

    def stream_profile(self):
        t = self.now_s() - self.start_s
        if t < 0.0:
            return
        ref = self.scenario.reference
        if t > ref.end_time_s:
            self.cmd_pub.publish(Twist())
            self.destroy_timer(self.profile_timer)
            return
        cmd = Twist()
        cmd.linear.x, cmd.angular.z = float(ref.v(t)), float(ref.w(t))
        self.cmd_pub.publish(cmd)


def main(args=None):
    return run(PathPublisherNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
