"""The follow_path action server (nav2_msgs/action/FollowPath) of
fuzzy_steering, so Nav2's navigator, with this node in place of its
controller server, or any action client hands it paths: goals are checked
and followed like reference_path messages, feedback (distance_to_goal,
speed) at 10 Hz, a new goal preempts the running one (which is aborted),
a cancel stops the robot. The progress check is the node's PathFollower's,
on this server's 10 Hz wall-clock timer. Imported only where nav2_msgs is
installed."""
import time

from nav2_msgs.action import FollowPath
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.clock import Clock, ClockType
from rclpy.task import Future

from hfuzzy_nav.ros.transforms import TransformMissing

FEEDBACK_PERIOD_S = 0.1
ODOMETRY_WAIT_S = 2.0    # a goal sent before the first odometry (right after activation) waits this long
ODOMETRY_STALE_S = 1.0   # odometry silent this long (wall clock) during a goal: it fails
# How long a finished goal (with its path) is kept for a client to fetch its result:
# rclpy's default, 900 s, lets a storm of goals pile up their paths in memory.
RESULT_RETENTION_S = 10.0


def key(handle):
    return bytes(handle.goal_id.uuid)


class Goal:
    """A running goal: its handle, and the Future its execution awaits."""

    def __init__(self, handle, outcome):
        self.handle, self.outcome = handle, outcome


class FollowPathServer:
    def __init__(self, node):
        self.node = node
        self.running = {}      # goal id -> Goal (handles are not hashable)
        self.odometry_waiters = []
        self.server = ActionServer(node, FollowPath, 'follow_path', execute_callback=self.execute,
                                   goal_callback=self.on_goal,
                                   handle_accepted_callback=self.accepted,
                                   cancel_callback=lambda _handle: CancelResponse.ACCEPT,
                                   result_timeout=RESULT_RETENTION_S)
        node.create_timer(FEEDBACK_PERIOD_S, self.on_timer,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))

    def on_goal(self, request):
        poses, limit = len(request.path.poses), self.node.p['max_path_poses']
        if poses > limit:
            self.node.get_logger().error(f'follow_path: goal rejected: {poses} poses, more than '
                                         f'max_path_poses {limit}', throttle_duration_sec=1.0)
            self.node.drop('follow_path', f'{poses} poses: over max_path_poses')
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    def accepted(self, handle):
        for other in [g.handle for g in self.running.values()]:   # preemption: the newest wins
            self.node.get_logger().info('follow_path: a new goal preempts the running one')
            node = self.node
            if node.goal is other:     # driven on until the new goal starts or fails
                node.goal, node.preempted = None, True
                node.follower.drop_goal()
            self.finish(other, ('aborted', 0, 'preempted by a new goal'))
        handle.execute()

    def odometry_arrived(self):
        for future in self.odometry_waiters:
            if not future.done():
                future.set_result(True)
        self.odometry_waiters = []

    async def wait_for_odometry(self):
        """True once odometry has come (at most ODOMETRY_WAIT_S from now)."""
        if self.node.odom_s is not None:
            return True
        future = Future()
        self.odometry_waiters.append(future)
        timer = self.node.create_timer(ODOMETRY_WAIT_S, lambda: future.done() or future.set_result(False),
                                       clock=Clock(clock_type=ClockType.STEADY_TIME))
        arrived = await future
        self.node.destroy_timer(timer)
        return arrived

    async def execute(self, handle):
        node = self.node
        outcome = Future()
        if not node.active:
            return self.result(handle, ('aborted', 'UNKNOWN', 'the controller is not active'))
        await self.wait_for_odometry()
        try:
            node.follow(handle.request.path, goal=handle)
        except ValueError as exc:
            node.get_logger().error(f'follow_path: goal refused: {exc}')
            if node.preempted:    # the goal it preempted must not drive on
                node.stop('the preempting goal was refused')
            code = 'TF_ERROR' if isinstance(exc, TransformMissing) else 'INVALID_PATH'
            return self.result(handle, ('aborted', code, str(exc)))
        self.running[key(handle)] = Goal(handle, outcome)
        await outcome
        return self.result(handle, outcome.result())

    def result(self, handle, outcome):
        status, code, message = outcome
        result = FollowPath.Result()
        result.error_code = getattr(FollowPath.Result, code) if isinstance(code, str) else code
        result.error_msg = message
        {'succeeded': handle.succeed, 'canceled': handle.canceled}.get(status, handle.abort)()
        self.running.pop(key(handle), None)
        return result

    def finish(self, handle, outcome):
        """End a goal's execution with (status, error code or its name, message)."""
        goal = self.running.pop(key(handle), None)
        if goal is not None and not goal.outcome.done():
            goal.outcome.set_result(outcome)

    def poll(self):
        """Cancel requests, from the control loop and the timer: stop at once."""
        goal = self.node.goal
        if goal is not None and goal.is_cancel_requested:
            self.node.get_logger().info('follow_path: cancelled: stopping')
            self.node.stop('cancelled', ('canceled', 0, 'cancelled'))
        for goal in [g for g in self.running.values() if g.handle.is_cancel_requested]:
            self.finish(goal.handle, ('canceled', 0, 'cancelled'))

    def on_timer(self):
        self.poll()
        node = self.node
        goal = None if node.goal is None else self.running.get(key(node.goal))
        if goal is None:
            return
        now = time.monotonic()
        if node.odom_wall_s is None or now - node.odom_wall_s > ODOMETRY_STALE_S:
            node.stop('odometry stale', ('aborted', 'FAILED_TO_MAKE_PROGRESS', 'no odometry for '
                                         f'{ODOMETRY_STALE_S:g} s'))
            return
        pose = node.robot_pose(node.path_frame)
        if pose is None:
            return
        remaining, outcome = node.follower.progress(pose[0], pose[1], now)
        feedback = FollowPath.Feedback()
        feedback.distance_to_goal = float(remaining)
        feedback.speed = float(node.speed[0])
        goal.handle.publish_feedback(feedback)
        if outcome.ended:
            node.end_path(outcome)
