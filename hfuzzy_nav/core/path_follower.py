"""Following one path without ROS: the decisions of the fuzzy_steering node,
in the shape of Nav2 Regulated Pure Pursuit's computeVelocityCommands.

A path is set timed (a SampledReference and the time its t = 0 is) or
untimed (points, timed from the robot's nearest point and speed by
core.path_timing). Each control tick then turns the robot's pose and the
time into the steering law's (v, w) for the reference at that time, and an
Outcome: running; succeeded (a goal, within goal_tolerance_m of its last
pose once the reference has ended); done (a path that is no goal,
done_after_s after its reference ended); failed (a goal still away
done_after_s after its reference ended: PATIENCE_EXCEEDED). A progress check
at the caller's pace fails a path whose distance to go has not shrunk by
min_progress_m in progress_timeout_s (FAILED_TO_MAKE_PROGRESS). An ended
outcome ends the path. The speed and acceleration limits on what is sent
(core.command_limits) are the caller's: they apply to relayed commands too."""
import math
from dataclasses import dataclass

import numpy as np

from hfuzzy_nav.core.path_timing import SpeedLimits, timed_reference

RUNNING, SUCCEEDED, DONE, FAILED = 'running', 'succeeded', 'done', 'failed'
# The failures, by the names of nav2_msgs/action/FollowPath's error codes.
PATIENCE_EXCEEDED = 'PATIENCE_EXCEEDED'
FAILED_TO_MAKE_PROGRESS = 'FAILED_TO_MAKE_PROGRESS'

END_PARAMETERS = ('goal_tolerance_m', 'done_after_s', 'progress_timeout_s', 'min_progress_m')
TIME_LAW_PARAMETERS = ('cruise_speed_mps', 'max_speed_mps', 'max_rate_radps', 'max_accel_mps2',
                       'max_lateral_accel_mps2')
PARAMETERS = END_PARAMETERS + TIME_LAW_PARAMETERS


@dataclass(frozen=True)
class Outcome:
    """What a tick or a progress check decided: `status` (RUNNING, SUCCEEDED,
    DONE, FAILED), a failure's `code` and the `reason`. A running outcome with
    a reason: this tick's command was replaced by a stop."""
    status: str
    code: str = ''
    reason: str = ''

    @property
    def ended(self):
        return self.status != RUNNING


KEEP_GOING = Outcome(RUNNING)


class PathFollower:
    """The path being followed, its time law and its end: set a path, then
    call compute_velocity_commands each control tick."""

    def __init__(self, parameters, steering):
        """parameters: a mapping holding at least PARAMETERS (SI units, other keys
        ignored); steering: a law with set_reference(sampled) and command(...) -> (v, w)."""
        missing = [k for k in PARAMETERS if k not in parameters]
        if missing:
            raise ValueError(f'PathFollower needs the parameters {missing}')
        self.parameters = {k: parameters[k] for k in PARAMETERS}
        self.steering = steering
        self.reference = None      # SampledReference, t in s from start_s
        self.start_s = None
        self.untimed = False
        self.goal = False          # ends on goal_tolerance_m (else done_after_s after the reference)
        self._clear()

    @property
    def following(self):
        return self.reference is not None

    # -- setting up ---------------------------------------------------------

    def set_parameters(self, values):
        """Take the values of PARAMETERS among `values` (others ignored). Returns
        True when an untimed path's time law is among them: retime() it then."""
        self.parameters.update({k: v for k, v in values.items() if k in PARAMETERS})
        return self.untimed and any(k in values for k in TIME_LAW_PARAMETERS)

    def set_steering(self, steering):
        """Steer with `steering` from now on, on the path being followed."""
        self.steering = steering
        if self.reference is not None:
            steering.set_reference(self.reference)

    def set_timed_path(self, reference, start_s, goal=False):
        """Follow `reference` (a SampledReference) whose t = 0 is at start_s (s);
        `goal`: it ends on reaching its last pose. ValueError if it cannot be."""
        self._follow(reference, start_s, goal, None)

    def set_untimed_path(self, xs_m, ys_m, robot_pose, robot_speed_mps, time_s, goal=False):
        """Follow the points (xs_m, ys_m) timed from the robot's pose (x, y, theta)
        and forward speed at time_s (s). ValueError if it cannot be (no pose: None)."""
        reference = self._time_law(xs_m, ys_m, robot_pose, robot_speed_mps, time_s)
        self._follow(reference, time_s, goal, (xs_m, ys_m), untimed=True)

    def retime(self, robot_pose, robot_speed_mps, time_s):
        """Time the rest of the untimed path again at the current limits, from the
        robot's pose and speed at time_s. ValueError (path unchanged) if it cannot be."""
        if not self.untimed:
            raise ValueError('only an untimed path is timed again')
        reference = self._time_law(*self._points_xy, robot_pose, robot_speed_mps, time_s)
        self.reference, self.start_s = reference, time_s
        self.steering.set_reference(reference)

    def drop_goal(self):
        """Drive on as a path that is no goal (a preempted goal's, until the next one)."""
        self.goal = False

    def clear(self):
        """Follow nothing."""
        self._clear()

    # -- each tick ----------------------------------------------------------

    def compute_velocity_commands(self, pose, time_s):
        """(v m/s, w rad/s, Outcome) for the robot at pose (x, y, theta in the
        path's frame) at time_s (the clock of the path's times); ended: (0, 0)."""
        if self.reference is None:
            raise RuntimeError('no path to follow: set one first')
        p = self.parameters
        t = time_s - self.start_s
        end = self.reference.end_time_s
        if t >= end and self.goal:
            gap = math.hypot(pose[0] - float(self.reference.x[-1]),
                             pose[1] - float(self.reference.y[-1]))
            if gap <= p['goal_tolerance_m']:
                return 0.0, 0.0, self._end(Outcome(
                    SUCCEEDED, reason=f'goal reached ({gap:.3f} m from the last pose)'))
            if t > end + p['done_after_s']:
                return 0.0, 0.0, self._end(Outcome(
                    FAILED, PATIENCE_EXCEEDED,
                    f"{gap:.2f} m from the goal {p['done_after_s']:g} s after the reference ended"))
        elif t > end + p['done_after_s']:
            return 0.0, 0.0, self._end(Outcome(DONE, reason='reference path done'))
        rx, ry, rth, rv, rw = self.reference.at(t)
        v, w = self.steering.command(*pose, rx, ry, rth, rv, rw)
        if not (math.isfinite(v) and math.isfinite(w)):
            return 0.0, 0.0, Outcome(RUNNING, reason='the steering law gave a non-finite command')
        return v, w, KEEP_GOING

    def distance_to_goal(self, x_m, y_m):
        """Arc length (m) left from the path point nearest (x_m, y_m)."""
        gx, gy = self._points
        i = int(((gx - x_m) ** 2 + (gy - y_m) ** 2).argmin())
        return float(self._remaining_m[i])

    def progress(self, x_m, y_m, now_s):
        """(distance to goal m, Outcome) for the robot at (x_m, y_m) at now_s (s on
        a steady clock, at the caller's pace): failed with no progress."""
        remaining = self.distance_to_goal(x_m, y_m)
        p = self.parameters
        if self._best_since_s is None or remaining < self._best_m - p['min_progress_m']:
            self._best_m, self._best_since_s = remaining, now_s
        elif now_s - self._best_since_s > p['progress_timeout_s']:
            return remaining, self._end(Outcome(
                FAILED, FAILED_TO_MAKE_PROGRESS,
                f"{remaining:.2f} m to go and no {p['min_progress_m']:g} m of progress in "
                f"{p['progress_timeout_s']:g} s"))
        return remaining, KEEP_GOING

    # -- inside -------------------------------------------------------------

    def _time_law(self, xs_m, ys_m, robot_pose, robot_speed_mps, time_s):
        if robot_pose is None or time_s is None:
            raise ValueError('an untimed path starts at the robot: no odometry yet')
        p = self.parameters
        cruise = min(p['cruise_speed_mps'], p['max_speed_mps'])   # bounded by the limit
        limits = SpeedLimits(cruise, p['max_accel_mps2'], p['max_lateral_accel_mps2'],
                             p['max_rate_radps'])
        return timed_reference(xs_m, ys_m, limits, robot_pose[:2], max(0.0, robot_speed_mps))

    def _follow(self, reference, start_s, goal, points_xy, untimed=False):
        self.steering.set_reference(reference)
        self._clear()
        self.reference, self.start_s = reference, start_s
        self.untimed, self.goal, self._points_xy = untimed, goal, points_xy
        # The distance to go is measured along the path as first set (a retimed
        # rest keeps it).
        gx, gy, _, _ = reference.path_points()
        self._points = (gx, gy)
        along = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(gx), np.diff(gy)))])
        self._remaining_m = along[-1] - along

    def _clear(self):
        self.reference, self.start_s = None, None
        self.untimed, self.goal, self._points_xy = False, False, None
        self._points, self._remaining_m = None, None
        self._best_m, self._best_since_s = math.inf, None

    def _end(self, outcome):
        self._clear()
        return outcome
