"""path_publisher: a scenario's reference on `reference_path` (transient
local, stamped with when the robot should be at each pose). For a
velocity-mode scenario it also streams the profile on `cmd_vel_in`."""
from geometry_msgs.msg import Twist
from nav_msgs.msg import Path

from hfuzzy_nav.core.errors import HfuzzyError
from hfuzzy_nav.core.reference import SampledReference
from hfuzzy_nav.core.scenarios import load_scenario
from hfuzzy_nav.ros.common import HfuzzyNode, run
from hfuzzy_nav.ros.conversions import reference_to_path
from hfuzzy_nav.ros.graph import node
from hfuzzy_nav.ros.parameters import StartupError
from hfuzzy_nav.ros.qos import CONTROL_QOS, LATCHED_QOS


class PathPublisherNode(HfuzzyNode):
    entry = node('path_publisher')

    def __init__(self):
        super().__init__()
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
