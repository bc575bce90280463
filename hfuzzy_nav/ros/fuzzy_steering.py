"""fuzzy_steering: a reference path + odom to cmd_vel (position mode), or
cmd_vel_in relayed to cmd_vel (velocity mode). `mode` switches live. The
steering law is the preset's `steering.algorithm`: the paper's fuzzy
steering, or a baseline (kanayama, pure_pursuit) for comparison.

Paths come on `reference_path` (any durability) or as goals of the
`follow_path` action (nav2_msgs/action/FollowPath, when nav2_msgs is
installed), in the odometry frame or in `map_frame_id` through map -> odom
from /tf. A timed path (pose stamps increasing) is followed as stamped; an
untimed one (stamps zero or all equal: a planner's, RViz's) gets a time law
along its arc length (core.path_timing) from the robot's nearest point and
speed. What to command and when a path ends is core.path_follower's: this
node maps messages, parameters and goals onto it. Every command is limited
in speed and acceleration (core.command_limits); stops (path done, cancel,
deactivation, mode switch) are sent at once.

A command is computed for each odometry message (at most one per
sample_time_s of its stamps), for the reference at the odometry's stamp: the
loop runs at the encoders' pace, and stops commanding when odometry stops
(the velocity controller then times out to 0 V)."""
import math
import time

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry, Path
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.serialization import deserialize_message

from hfuzzy_nav.core.clock_watch import BACK, FORWARD, ClockWatch
from hfuzzy_nav.core.command_limits import CommandLimiter
from hfuzzy_nav.core.frames import compose
from hfuzzy_nav.core.path_follower import FAILED, SUCCEEDED, PathFollower
from hfuzzy_nav.core.path_timing import is_untimed
from hfuzzy_nav.ros.common import CLOCK_STALL_S, HfuzzyNode, run, within
from hfuzzy_nav.ros.conversions import (MAX_COORDINATE_M, path_arrays, path_pose_count,
                                        planar_pose,
                                        reference_to_path, s_to_stamp, stamp_to_s,
                                        timed_path_to_reference)
from hfuzzy_nav.ros.graph import node
from hfuzzy_nav.ros.parameters import accept
from hfuzzy_nav.ros.preset_parameters import PresetParameters
from hfuzzy_nav.ros.raw_take import RawTake, SideParticipant, gil_free_available
from hfuzzy_nav.ros.qos import (CONTROL_QOS, LATCHED_PATH_INTAKE_QOS, LATCHED_QOS, PATH_INTAKE_QOS,
                                SENSOR_QOS, TF_QOS, TF_STATIC_QOS)
from hfuzzy_nav.ros.transforms import TFMessage, EdgeListener, TransformMissing

IDLE_ZERO_COMMANDS = 5  # zero Twists sent when a path ends, before going silent
DUPLICATE_WINDOW_S = 1.0   # a latched path arrives on both subscriptions within this
MAX_RELAY_INTERVAL_S = 0.5   # velocity mode: a longer gap between cmd_vel_in counts as this
LIMIT_KEYS = ('max_speed_mps', 'max_rate_radps', 'max_accel_mps2', 'max_angular_accel_radps2')


class FuzzySteeringNode(HfuzzyNode):
    entry = node('fuzzy_steering')
    managed_capable = True

    def __init__(self):
        super().__init__()
        self.presets = PresetParameters(self, self.entry.preset_sections)
        self.follower = PathFollower(self.p, self.presets.preset.make_steering())
        self.goal = None           # the follow_path goal handle whose path is followed
        self.path_frame = None     # the frame of the path followed
        self.preempted = False     # it is a preempted goal's: driven on until the new goal starts
        self.pose = None           # (x, y, theta) from odom, odometry frame
        self.speed = (0.0, 0.0)    # measured (v, w) from odom
        self.odom_s = None         # the last odometry stamp
        self.odom_wall_s = None    # when it came (steady clock)
        self.last_relay_wall_s = None
        self.zeros_left = 0
        self.last_command_s = None
        self.clock_watch = ClockWatch(CLOCK_STALL_S)
        self.recent_paths = []
        self.limiter = CommandLimiter(*(self.p[k] for k in LIMIT_KEYS))
        self.map_to_odom = EdgeListener(self.p['map_frame_id'], self.p['frame_id'],
                                        self.p['transform_timeout_s'])
        if self.p['cmd_vel_stamped']:
            self.pub = self.create_publisher(TwistStamped, 'cmd_vel', CONTROL_QOS)
        else:
            self.pub = self.create_publisher(Twist, 'cmd_vel', CONTROL_QOS)
        # The path as followed, timed (an untimed one with its time law): what
        # a bag needs to compare the run against.
        self.followed_pub = self.create_publisher(Path, 'followed_path', LATCHED_QOS)
        quiet = SubscriptionEventCallbacks(incompatible_qos=lambda _event: None)
        # Raw, taken off the executor's thread, and received by a DDS
        # participant of its own (node <name>_path_intake): a path is refused
        # from its length before it is copied or deserialized, and a huge one
        # never holds up odom or the commands (ros/raw_take.py).
        self.path_side = SideParticipant(self, 'path_intake') if gil_free_available() else None
        self.path_takes = [
            RawTake(self, Path, 'reference_path', LATCHED_PATH_INTAKE_QOS,
                    lambda raw, head, length: self.on_raw_path(raw, head, length, 'latched'),
                    self.admit_path, side=self.path_side,
                    event_callbacks=quiet),   # volatile publishers: the other one
            RawTake(self, Path, 'reference_path', PATH_INTAKE_QOS,
                    lambda raw, head, length: self.on_raw_path(raw, head, length, 'volatile'),
                    self.admit_path, side=self.path_side)]
        self.watch_input(Odometry, 'odom', self.on_odom, SENSOR_QOS, stops=True)
        self.watch_input(Twist, 'cmd_vel_in', self.on_cmd_in, CONTROL_QOS, stops=True)
        if TFMessage is not None:
            self.create_subscription(TFMessage, '/tf', self.map_to_odom.on_message, TF_QOS)
            self.create_subscription(TFMessage, '/tf_static', self.map_to_odom.on_static,
                                     TF_STATIC_QOS)
        self.follow_path = None
        try:
            from hfuzzy_nav.ros.follow_path import FollowPathServer
        except ImportError as exc:
            self.get_logger().warning(f'no follow_path action: {exc} (scripts/setup-venv builds '
                                      'nav2_msgs; on ROS, install ros-jazzy-nav2-msgs)')
        else:
            self.follow_path = FollowPathServer(self)
        self.add_on_set_parameters_callback(self.on_parameters)

    def on_parameters(self, params):
        updates, preset, reason = self.presets.check_parameters(self.entry.schema.by_name, params)
        if reason:
            return accept(False, reason)
        if preset is not None:
            self.follower.set_steering(preset.make_steering())
        if updates.get('mode', self.p['mode']) != self.p['mode']:
            self.get_logger().info(f"mode: {self.p['mode']} -> {updates['mode']}")
            if self.goal is not None:
                self.stop('mode switched', ('aborted', 0, f"mode switched to {updates['mode']}"))
            else:   # a topic path pauses: back in position mode, it goes on at its own times
                self.zeros_left = IDLE_ZERO_COMMANDS   # stop what the old mode commanded
                self.limiter.reset()
        self.p.update({k: v for k, v in updates.items() if k in self.p})
        if any(k in updates for k in LIMIT_KEYS):
            last = self.limiter.last
            self.limiter = CommandLimiter(*(self.p[k] for k in LIMIT_KEYS))
            self.limiter.reset(*last)
        if self.follower.set_parameters(updates):
            self.retime()        # the rest of an untimed path, at the new limits
        self.map_to_odom.timeout_s = self.p['transform_timeout_s']
        return accept()

    # -- paths --------------------------------------------------------------

    def destroy_node(self):
        # here, not in finalise: a hang tearing the side participant down is
        # bounded like the node's own teardown (common.run)
        for take in self.path_takes:
            take.stop()
        if self.path_side is not None:
            self.path_side.close()
        super().destroy_node()

    def admit_path(self, head, _length):
        """On the taker thread, from the first bytes: whether to copy the whole path."""
        return path_pose_count(head) <= self.p['max_path_poses']

    def on_raw_path(self, raw, head, length, via):
        """A serialized Path (`raw`; None when admit_path refused it, `head` its
        first bytes): refused from its pose count when too long (the current
        reference goes on), else deserialized."""
        now = time.monotonic()
        key = raw if raw is not None else (head, length)
        self.recent_paths = [r for r in self.recent_paths if now - r[2] < DUPLICATE_WINDOW_S]
        if any(v != via and key == m for m, v, _ in self.recent_paths):
            return        # a transient-local publisher's path, on the other subscription too
        self.recent_paths.append((key, via, now))
        try:
            count = path_pose_count(head)
        except ValueError as exc:
            self.drop('reference_path', str(exc))
            return
        if raw is None or count > self.p['max_path_poses']:
            self.get_logger().error(f'reference path refused: {count} poses, more than '
                                    f"max_path_poses {self.p['max_path_poses']}",
                                    throttle_duration_sec=1.0)
            self.drop('reference_path', f'{count} poses: over max_path_poses')
            return
        self.on_path(deserialize_message(raw, Path))

    def on_path(self, msg):
        if not msg.poses:
            if self.goal is not None:
                self.drop('reference_path', 'an empty path does not cancel a follow_path goal: '
                          'cancel the goal')
            elif self.follower.following:
                self.get_logger().info('reference path cancelled')
                self.stop('cancelled')
            return
        if not self.active:
            self.drop('reference_path', 'not active (managed: configure and activate first)')
            return
        if self.goal is not None:
            self.drop('reference_path', 'a follow_path goal is running: cancel it first')
            return
        try:
            self.follow(msg)
        except ValueError as exc:
            self.get_logger().error(f'reference path refused: {exc}')
            self.drop('reference_path', str(exc))

    def follow(self, msg, goal=None):
        """Start following `msg`; ValueError with the reason when it cannot be."""
        if goal is not None and self.p['mode'] != 'position':
            raise ValueError("mode is 'velocity': goals are followed in mode 'position'")
        frame = msg.header.frame_id.lstrip('/')
        if frame not in (self.p['frame_id'], self.p['map_frame_id']):
            raise ValueError(f"frame {frame!r} is neither the odometry frame {self.p['frame_id']!r} "
                             f"nor map_frame_id {self.p['map_frame_id']!r}")
        if frame != self.p['frame_id'] and self.map_to_odom.fresh(self.odom_s) is None:
            raise TransformMissing(f"no fresh {self.p['map_frame_id']} -> {self.p['frame_id']} "
                                   f"transform on /tf (within transform_timeout_s "
                                   f"{self.p['transform_timeout_s']:g} s)")
        t, xs, ys, th = path_arrays(msg, self.p['max_path_poses'])
        was_idle = not self.follower.following
        untimed = is_untimed(t)
        if untimed:
            self.follower.set_untimed_path(xs, ys, self.robot_pose(frame), self.speed[0],
                                           self.odom_s, goal=goal is not None)
        else:
            self.follower.set_timed_path(*timed_path_to_reference(t, xs, ys, th),
                                         goal=goal is not None)
        self.goal, self.path_frame, self.preempted = goal, frame, False
        self.zeros_left = 0
        if was_idle:
            self.limiter.reset(*self.speed)   # ramp from what the robot does now
        reference = self.follower.reference
        self.followed_pub.publish(reference_to_path(reference, self.follower.start_s, frame))
        self.get_logger().info(f"tracking {'an untimed' if untimed else 'a'} path of "
                               f'{len(msg.poses)} poses in {frame!r} over '
                               f'{reference.end_time_s:.1f} s')

    def retime(self):
        """The rest of the untimed path timed again from the robot now, at the limits."""
        try:
            self.follower.retime(self.robot_pose(self.path_frame), self.speed[0], self.odom_s)
        except ValueError as exc:
            self.get_logger().warning(f'the path could not be timed again: {exc}')
            return
        reference = self.follower.reference
        self.followed_pub.publish(reference_to_path(reference, self.follower.start_s,
                                                    self.path_frame))
        self.get_logger().info(f'limits changed: the rest of the path timed again over '
                               f'{reference.end_time_s:.1f} s')

    def robot_pose(self, frame):
        """The robot's pose in `frame` (the odometry frame, or the map frame
        through a fresh map -> odom), or None."""
        if self.pose is None:
            return None
        if frame == self.p['frame_id']:
            return self.pose
        t = self.map_to_odom.fresh(self.odom_s)
        return None if t is None else compose(t, self.pose)

    def stop(self, why, outcome=None):
        """End tracking (the goal, if any, ends with `outcome`) and send zeros at once."""
        goal, self.goal = self.goal, None
        self.follower.clear()
        self.path_frame, self.preempted = None, False
        self.zeros_left = IDLE_ZERO_COMMANDS
        self.limiter.reset()
        self.send(0.0, 0.0, self.odom_s)
        self.zeros_left -= 1
        if goal is not None and self.follow_path is not None:
            self.follow_path.finish(goal, outcome or ('aborted', 0, why))

    def end_path(self, outcome):
        """Stop on an ended Outcome of the follower; a goal ends with it."""
        if outcome.status == FAILED:
            self.stop(outcome.reason, ('aborted', outcome.code, outcome.reason))
            return
        self.get_logger().info(outcome.reason)
        self.stop(outcome.status, ('succeeded', 0, '') if outcome.status == SUCCEEDED else None)

    def on_inactive(self):
        self.stop('deactivated', ('aborted', 0, 'the controller was deactivated'))

    def on_source_fault(self, topic):
        why = f'{topic}: not one trusted publisher'
        if self.follower.following:
            self.get_logger().error(f'{why}: the path is dropped')
        self.stop(why, ('aborted', 0, why))

    def watch_clock(self):
        """On a jump of the clock: stop, and drop the path (it was timed on the old clock)."""
        event = self.clock_watch.sample(self.get_clock().now().nanoseconds * 1e-9,
                                        time.monotonic())
        if event in (BACK, FORWARD):
            self.last_command_s = None
            self.last_relay_wall_s = None
            following = self.follower.following
            why = f'the clock jumped {event}'
            self.get_logger().warning(f'{why}: stopped' + (', the path timed on the old clock '
                                                           'dropped' if following else ''))
            self.stop(why, ('aborted', 0, f'{why}: the path was timed on the old clock'))

    # -- the loop -----------------------------------------------------------

    def on_odom(self, msg):
        self.watch_clock()
        pose = planar_pose(msg.pose.pose)
        if pose is None or not within(MAX_COORDINATE_M, *pose[:2]):
            self.drop('odom', 'pose not finite or beyond 1e6 m')
            return
        if msg.header.frame_id and msg.header.frame_id.lstrip('/') != self.p['frame_id']:
            self.drop('odom', f"frame {msg.header.frame_id!r} is not {self.p['frame_id']!r}")
            return
        tw = msg.twist.twist
        if within(self.p['max_speed_mps'] * 10.0, tw.linear.x) and within(100.0, tw.angular.z):
            self.speed = (tw.linear.x, tw.angular.z)
        self.pose = pose
        t = stamp_to_s(msg.header.stamp)
        self.odom_s = t
        self.odom_wall_s = time.monotonic()
        if self.follow_path is not None:
            self.follow_path.odometry_arrived()
        min_gap = 0.5 * self.presets.preset.sample_time_s
        if self.last_command_s is not None and 0.0 <= t - self.last_command_s < min_gap:
            return
        dt = self.presets.preset.sample_time_s if self.last_command_s is None else t - self.last_command_s
        self.last_command_s = t
        self.on_tick(t, dt)

    def on_cmd_in(self, msg):
        if self.p['mode'] != 'velocity' or not self.active:
            return
        if not (math.isfinite(msg.linear.x) and math.isfinite(msg.angular.z)):
            self.drop('cmd_vel_in', 'not finite')
            return
        now = time.monotonic()
        last, self.last_relay_wall_s = self.last_relay_wall_s, now
        dt = self.presets.preset.sample_time_s if last is None else min(now - last,
                                                                        MAX_RELAY_INTERVAL_S)
        self.send(*self.limiter.limit(msg.linear.x, msg.angular.z, dt), self.odom_s)

    def send(self, v, w, stamp_s):
        if self.p['cmd_vel_stamped']:
            msg = TwistStamped()
            msg.header.stamp = (self.get_clock().now().to_msg() if stamp_s is None
                                else s_to_stamp(stamp_s))
            msg.header.frame_id = self.p['base_frame_id']
            twist = msg.twist
        else:
            msg = twist = Twist()
        twist.linear.x, twist.angular.z = float(v), float(w)
        self.pub.publish(msg)

    def on_tick(self, stamp_s, dt_s):
        if self.follow_path is not None:
            self.follow_path.poll()
        if self.zeros_left:
            self.zeros_left -= 1
            self.send(0.0, 0.0, stamp_s)
            return
        frame = self.path_frame
        if self.p['mode'] != 'position' or not self.follower.following or not self.active:
            return
        pose = self.robot_pose(frame)
        if pose is None:
            self.get_logger().error(f"{frame} -> {self.p['frame_id']} is stale or gone: stopping")
            self.stop(f'no {frame} -> odometry transform',
                      ('aborted', 'TF_ERROR', f"the {frame} -> {self.p['frame_id']} transform is "
                       'stale or gone'))
            return
        v, w, outcome = self.follower.compute_velocity_commands(pose, stamp_s)
        if outcome.ended:
            self.end_path(outcome)
            return
        if outcome.reason:
            self.drop('command', outcome.reason)
        self.send(*self.limiter.limit(v, w, dt_s), stamp_s)

    def diagnostic_values(self):
        now = self.get_clock().now().nanoseconds * 1e-9
        follower = self.follower
        wall_age = None if self.odom_wall_s is None else time.monotonic() - self.odom_wall_s
        values = {'mode': self.p['mode'], 'active': self.active,
                  'odom age s': 'never' if self.odom_s is None else f'{now - self.odom_s:.3f}',
                  'odom wall age s': 'never' if wall_age is None else f'{wall_age:.3f}',
                  'tracking': 'no' if not follower.following else
                  f"{'goal' if self.goal is not None else 'topic'} path in {self.path_frame}, "
                  f"{'untimed' if follower.untimed else 'timed'}",
                  'command limited': self.limiter.limited}
        if follower.following and (wall_age is None or wall_age > 0.5):
            return DiagnosticStatus.ERROR, 'tracking but odometry is stale', values
        return DiagnosticStatus.OK, 'running', values


def main(args=None):
    return run(FuzzySteeringNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
