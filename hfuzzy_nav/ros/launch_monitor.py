"""The launcher's own node: watches the graph and keeps the ground truth and
the reference for the metrics."""
import math
import threading

import numpy as np
from geometry_msgs.msg import Twist
from rclpy.qos import QoSProfile
from nav_msgs.msg import Odometry, Path
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from hfuzzy_nav.core.metrics import tracking_metrics
from hfuzzy_nav.ros.conversions import path_to_reference, quaternion_to_yaw, stamp_to_s
from hfuzzy_nav.ros.common import GuardedNode
from hfuzzy_nav.ros.graph import node
from hfuzzy_nav.ros.qos import CONTROL_QOS, LATCHED_QOS

DEFAULT_PATH_FRAME = node('fuzzy_steering').schema.by_name['frame_id'].default
COUNTED = {'joint_states': JointState, 'wheel_voltages': Float64MultiArray, 'cmd_vel': Twist,
           'odom': Odometry}


class RunMonitor(GuardedNode):
    def __init__(self, context, path_frame=DEFAULT_PATH_FRAME):
        super().__init__('launch_monitor', context=context)
        self.path_frame = path_frame
        self.lock = threading.Lock()
        self.samples = []          # (t, x, y, theta, v, w) of ground truth
        self.reference = None
        self.start_s = None
        self.counts = {t: 0 for t in COUNTED}
        self.window_start_counts = None
        self.create_subscription(Odometry, 'ground_truth/odom', self.on_truth, CONTROL_QOS)
        # 10 deep: paths from others (the fault campaign's, a planner's) must not
        # push the run's own out of the queue before this thread takes it.
        self.create_subscription(Path, 'reference_path', self.on_path,
                                 QoSProfile(depth=10, reliability=LATCHED_QOS.reliability,
                                            durability=LATCHED_QOS.durability))
        for topic, kind in COUNTED.items():
            self.create_subscription(kind, topic, self._counter(topic), CONTROL_QOS)

    def _counter(self, topic):
        def count(_msg):
            self.counts[topic] += 1
        return count

    def on_truth(self, msg):
        p, tw = msg.pose.pose, msg.twist.twist
        with self.lock:
            self.samples.append((stamp_to_s(msg.header.stamp), p.position.x, p.position.y,
                                 quaternion_to_yaw(p.orientation), tw.linear.x, tw.angular.z))

    def on_path(self, msg):
        """The path the steering follows: the newest valid one in its frame."""
        if not msg.poses or msg.header.frame_id != self.path_frame:
            return
        try:
            self.reference, self.start_s = path_to_reference(msg)
        except ValueError as exc:
            self.get_logger().warning(f'reference path ignored: {exc}', throttle_duration_sec=1.0)

    def sim_now_s(self):
        return self.get_clock().now().nanoseconds * 1e-9

    def graph_ready(self, node_names):
        names = {n for n, _ in self.get_node_names_and_namespaces()}
        return (all(n in names for n in node_names)
                and self.counts['odom'] > 0 and self.counts['wheel_voltages'] > 0)

    def subscribed(self, node_name, topics):
        """Whether `node_name` subscribes to every one of `topics`."""
        for topic in topics:
            full = self.resolve_topic_name(topic)
            if not any(i.node_name == node_name for i in self.get_subscriptions_info_by_topic(full)):
                return False
        return True

    def mark_window(self):
        self.window_start_counts = dict(self.counts)

    def window_counts(self):
        base = self.window_start_counts or {t: 0 for t in COUNTED}
        return {t: self.counts[t] - base[t] for t in COUNTED}

    def current_error_m(self):
        with self.lock:
            if not self.samples or self.reference is None:
                return math.nan
            t, x, y = self.samples[-1][:3]
        rx, ry = self.reference.at(t - self.start_s)[:2]
        return math.hypot(rx - x, ry - y)

    def metrics(self, start_s, end_s, wall_time_s):
        with self.lock:
            rows = np.array([s for s in self.samples if start_s <= s[0] <= end_s + 1e-9])
        if rows.size == 0:
            raise RuntimeError('no ground truth received during the run')
        return tracking_metrics(rows[:, 0] - start_s, rows[:, 1], rows[:, 2], rows[:, 3],
                                rows[:, 4], rows[:, 5], self.reference, wall_time_s=wall_time_s)
