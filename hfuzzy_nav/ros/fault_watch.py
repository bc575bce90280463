"""The fault campaign's observer node: records the graph's outputs (wall time
of arrival), counts any that are not finite or out of range, and injects
marked hostile inputs on demand (hfuzzy_nav/studies/faults.py drives it)."""
import math
import threading
import time

from geometry_msgs.msg import PoseWithCovarianceStamped, Twist
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path as PathMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from hfuzzy_nav.core.reference import PathReference, SampledReference, SegmentPath, TrapezoidSpeed, line
from hfuzzy_nav.ros import graph
from hfuzzy_nav.ros.common import GuardedNode
from hfuzzy_nav.ros.conversions import odometry_msg, reference_to_path, s_to_stamp, stamp_to_s
from hfuzzy_nav.ros.qos import CONTROL_QOS, LATCHED_QOS

MARK = 'fault_injection'
ODOM_TRUTH_M = 0.5        # odometry further than this from the ground truth is wrong
LIMITS = graph.SCENARIO_LIMITS['velocity_controller']   # what the campaign's runs get
ZERO_HOLD_S = 0.2         # 0 V must hold this long to count as stopped


class Watch(GuardedNode):
    """Records the graph's outputs (wall time of arrival), counts any that are
    not finite or out of range, and injects marked hostile inputs on demand."""

    def __init__(self, context, supply_V):
        super().__init__('fault_watch', context=context)
        self.supply_V = supply_V
        self.lock = threading.Lock()
        self.truth, self.applied, self.commanded = [], [], []
        self.truth_stamped, self.odom_stamped = [], []   # (stamp, x, y); odom's with arrival
        self.cmd_times = []    # arrival of each of the graph's own cmd_vel
        self.bad, self.seen = {}, {}
        self.injecting = False
        self.injected = 0
        sub = self.create_subscription
        sub(Odometry, 'ground_truth/odom', self.on_truth, CONTROL_QOS)
        sub(Float64MultiArray, 'wheel_voltages_applied', self.on_applied, CONTROL_QOS)
        sub(Float64MultiArray, 'wheel_voltages', self.on_commanded, CONTROL_QOS)
        sub(Twist, 'cmd_vel', self.on_cmd, CONTROL_QOS)
        sub(Odometry, 'odom', self.on_odom, CONTROL_QOS)
        self.pubs = {}     # created with the first injection: until then, no second publisher
        self.last_joints = None
        self.create_subscription(JointState, 'joint_states', self.on_joints, CONTROL_QOS)
        self.create_timer(0.05, self.inject)

    def count(self, topic, ok):
        self.seen[topic] = self.seen.get(topic, 0) + 1
        if not ok:
            self.bad[topic] = self.bad.get(topic, 0) + 1

    def volts_ok(self, data):
        return len(data) == 2 and all(-self.supply_V <= v <= self.supply_V for v in data)

    def on_truth(self, msg):
        p, v = msg.pose.pose.position, msg.twist.twist.linear.x
        with self.lock:
            self.truth.append((time.monotonic(), p.x, p.y, v))
            self.truth_stamped.append((stamp_to_s(msg.header.stamp), p.x, p.y))

    def on_applied(self, msg):
        self.count('wheel_voltages_applied', self.volts_ok(msg.data))
        with self.lock:
            self.applied.append((time.monotonic(), *msg.data))

    def on_commanded(self, msg):
        if msg.layout.dim and msg.layout.dim[0].label == MARK:
            return
        self.count('wheel_voltages', self.volts_ok(msg.data))
        with self.lock:
            self.commanded.append((time.monotonic(), *msg.data))

    def on_cmd(self, msg):
        if msg.linear.y == 1.0:   # the mark of an injected command
            return
        with self.lock:
            self.cmd_times.append(time.monotonic())
        self.count('cmd_vel', -LIMITS['max_speed_mps'] <= msg.linear.x <= LIMITS['max_speed_mps']
                   and -LIMITS['max_rate_radps'] <= msg.angular.z <= LIMITS['max_rate_radps'])

    def on_odom(self, msg):
        """Odometry must stay finite and near the ground truth (a glitch let through
        would put it metres or kilometres off)."""
        if msg.child_frame_id == MARK:
            return
        p = msg.pose.pose.position
        with self.lock:
            truth = self.truth[-1] if self.truth else None
            self.odom_stamped.append((time.monotonic(), stamp_to_s(msg.header.stamp), p.x, p.y))
        near = truth is None or math.hypot(p.x - truth[1], p.y - truth[2]) <= ODOM_TRUTH_M
        self.count('odom', near and math.isfinite(msg.twist.twist.linear.x))

    def on_joints(self, msg):
        if MARK not in msg.name:
            self.last_joints = msg

    def start_twin(self, period_s=0.01):
        """Republish the last encoder reading on joint_states from now on, as a
        stale driver's twin would (a second publisher)."""
        twin = self.create_publisher(JointState, 'joint_states', CONTROL_QOS)

        def republish():
            if self.last_joints is not None:
                twin.publish(self.last_joints)
        self.create_timer(period_s, republish)

    def inject(self):
        """One round of hostile messages on every input (20 Hz while injecting)."""
        if not self.injecting or self.last_joints is None:
            return
        if not self.pubs:
            pub = self.create_publisher
            self.pubs = {'cmd_vel': pub(Twist, 'cmd_vel', CONTROL_QOS),
                         'joint_states': pub(JointState, 'joint_states', CONTROL_QOS),
                         'wheel_voltages': pub(Float64MultiArray, 'wheel_voltages', CONTROL_QOS),
                         'odom': pub(Odometry, 'odom', CONTROL_QOS),
                         'pose_correction': pub(PoseWithCovarianceStamped, 'pose_correction',
                                                CONTROL_QOS),
                         'reference_path': pub(PathMsg, 'reference_path', LATCHED_QOS)}
        k = self.injected = self.injected + 1
        real = self.last_joints
        cmd = Twist()
        cmd.linear.x, cmd.linear.y = (1e308, float('nan'))[k % 2], 1.0
        self.pubs['cmd_vel'].publish(cmd)
        js = JointState(name=[*real.name, MARK])
        t = stamp_to_s(real.header.stamp)
        js.header.stamp = s_to_stamp(t + 0.005)   # between two real readings: judged on its step
        if k % 2:   # an encoder glitch: a 1e6 rad jump on one wheel
            js.position = [real.position[0] + 1e6, real.position[1], 0.0]
            js.velocity = [1e8, real.velocity[1] if len(real.velocity) > 1 else 0.0, 0.0]
        else:       # a reading stamped 1000 s in the future
            js.header.stamp = s_to_stamp(t + 1000.0)
            js.position = [real.position[0], real.position[1], 0.0]
        self.pubs['joint_states'].publish(js)
        bad_v = Float64MultiArray(data=[float('nan'), 1e308])
        bad_v.layout.dim = [MultiArrayDimension(label=MARK, size=2, stride=2)]
        self.pubs['wheel_voltages'].publish(bad_v)
        odom = odometry_msg(real.header.stamp, 'odom', MARK, float('nan'), 0.0, 0.0, 0.0, 0.0,
                            [0.0] * 6, [0.0] * 6)
        self.pubs['odom'].publish(odom)
        self.pubs['odom'].publish(odometry_msg(real.header.stamp, 'elsewhere', MARK, 50.0, 50.0,
                                               0.0, 0.0, 0.0, [0.0] * 6, [0.0] * 6))
        corr = PoseWithCovarianceStamped()
        corr.pose.pose.position.x = float('inf')
        self.pubs['pose_correction'].publish(corr)
        if k % 20 == 0:   # paths the steering must refuse: another frame, a single pose
            ref = PathReference(SegmentPath([line(5.0)]), TrapezoidSpeed(5.0, 0.5, 0.5))
            elsewhere = reference_to_path(SampledReference.from_reference(ref, 0.1), t, 'map')
            self.pubs['reference_path'].publish(elsewhere)
            single = reference_to_path(SampledReference.from_reference(ref, 0.1), t)
            single.poses = single.poses[:1]
            self.pubs['reference_path'].publish(single)

    def speed(self):
        with self.lock:
            return abs(self.truth[-1][3]) if self.truth else 0.0

    def distance_since(self, t0):
        with self.lock:
            pts = [(x, y) for t, x, y, _ in self.truth if t >= t0]
        return sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(pts, pts[1:]))

    def odom_error_m(self, at):
        """How far the last odom that arrived by wall time `at` is from the
        ground truth of the same stamp (the nearest one); None without either."""
        with self.lock:
            odom = [o for o in self.odom_stamped if o[0] <= at]
            truth = list(self.truth_stamped)
        if not odom or not truth:
            return None
        _, stamp, x, y = odom[-1]
        _, tx, ty = min(truth, key=lambda s: abs(s[0] - stamp))
        return math.hypot(x - tx, y - ty)

    def start_rogue_cmd_vel(self, rate_hz=5000.0):
        """A second cmd_vel publisher, as fast as rate_hz, from a thread of
        its own until stop_rogue(): a rogue teleop pushing the robot around."""
        rogue = self.create_publisher(Twist, 'cmd_vel', CONTROL_QOS)
        cmd = Twist()
        cmd.linear.x, cmd.linear.y, cmd.angular.z = 0.5, 1.0, 1.5   # linear.y: the mark
        self.rogue_sent = 0
        self.rogue_stop = threading.Event()

        def flood():
            start = time.monotonic()
            while not self.rogue_stop.is_set():
                ahead = start + self.rogue_sent / rate_hz - time.monotonic()
                if ahead > 0.0:     # sleeps of 1 ms, not 0.2: a sleep wakes late anyway
                    time.sleep(max(ahead, 0.001))
                    continue
                rogue.publish(cmd)
                self.rogue_sent += 1
        self.rogue_thread = threading.Thread(target=flood, daemon=True)
        self.rogue_thread.start()

    def stop_rogue(self):
        self.rogue_stop.set()
        self.rogue_thread.join(5.0)

    def longest_cmd_gap(self, t0, t1=math.inf):
        """The longest wall time between two cmd_vel messages from t0 to t1 (None: under two)."""
        with self.lock:
            times = [t for t in self.cmd_times if t0 <= t <= t1]
        return max((b - a for a, b in zip(times, times[1:])), default=None)

    def zero_since(self, t0, series):
        """Wall seconds from t0 to the first sample of `series` from which 0 V holds to the end."""
        with self.lock:
            rows = [r for r in getattr(self, series) if r[0] >= t0]
        first = None
        for t, left_V, right_V in rows:
            if left_V == 0.0 and right_V == 0.0:
                first = t if first is None else first
            else:
                first = None
        if first is None or rows[-1][0] - first < ZERO_HOLD_S:
            return None
        return first - t0
