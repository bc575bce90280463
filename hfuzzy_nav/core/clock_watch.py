"""The node's clock seen against a steady one, so that no input timeout can
stop with the clock or be fooled by a jump.

A node's clock is ROS time: the system clock, or sim time from /clock, which
stops when its source dies and jumps back when the source restarts. The
watch is sampled with both clocks (every input and every steady tick) and
says what happened since the last sample:

- `stalled`: ROS time has not advanced for `stall_after_s` of steady time
  (a dead /clock source). Inputs then age by steady time (`InputAge`).
- `back`: ROS time went back by more than JUMP_TOLERANCE_S (the source
  restarted; the system clock was set back).
- `forward`: ROS time advanced by more than `max_jump_s` beyond what
  MAX_TIME_SCALE times the steady time since the last sample allows.

A jump is reported once; the nodes stop the robot, drop what was timed on
the old clock and restart what was judged by it."""

OK, STALLED, BACK, FORWARD = 'ok', 'stalled', 'back', 'forward'
JUMP_TOLERANCE_S = 1e-3   # the system clock's own resolution and NTP slew are far below
MAX_TIME_SCALE = 100.0    # the fastest sim time runs (diff_drive_sim's real_time_factor bound)


class ClockWatch:
    def __init__(self, stall_after_s=0.5, max_jump_s=1.0):
        if not stall_after_s > 0.0 or not max_jump_s > 0.0:
            raise ValueError(f'stall_after_s and max_jump_s must be > 0, got '
                             f'{stall_after_s} and {max_jump_s}')
        self.stall_after_s = stall_after_s
        self.max_jump_s = max_jump_s
        self.last = None            # (ros_s, steady_s) of the last sample
        self.advanced_steady_s = None   # steady time when ROS time last advanced
        self.jumps = 0

    def sample(self, ros_s, steady_s):
        """What the clock did since the last sample: OK, STALLED, BACK or FORWARD.
        ROS time 0 (sim time before the first /clock) is a clock not started:
        stalled once it lasts, never a jump."""
        if self.last is None or self.last[0] <= 0.0:
            if self.last is None or ros_s > 0.0:
                self.advanced_steady_s = steady_s
            self.last = (ros_s, steady_s)
            return self._stalled(steady_s)
        last_ros, last_steady = self.last
        self.last = (ros_s, steady_s)
        step = ros_s - last_ros
        if step < -JUMP_TOLERANCE_S:
            return self._jumped(BACK, steady_s)
        if step > self.max_jump_s + MAX_TIME_SCALE * max(0.0, steady_s - last_steady):
            return self._jumped(FORWARD, steady_s)
        if step > 0.0:
            self.advanced_steady_s = steady_s
            return OK
        return self._stalled(steady_s)

    def _jumped(self, kind, steady_s):
        self.jumps += 1
        self.advanced_steady_s = steady_s
        return kind

    def _stalled(self, steady_s):
        return STALLED if steady_s - self.advanced_steady_s > self.stall_after_s else OK

    @property
    def stalled(self):
        """Whether the last sample found the clock stopped."""
        return (self.last is not None and self.advanced_steady_s is not None
                and self.last[1] - self.advanced_steady_s > self.stall_after_s)


class InputAge:
    """When an input last arrived, on both clocks; its age is the ROS-clock age,
    or the steady age while the ROS clock is stalled (sim time with its source
    dead: no ROS-clock age ever grows then)."""

    def __init__(self):
        self.ros_s = None
        self.steady_s = None

    def arrived(self, ros_s, steady_s):
        self.ros_s, self.steady_s = ros_s, steady_s

    def forget(self):
        self.ros_s = self.steady_s = None

    def age_s(self, ros_s, steady_s, stalled):
        """Seconds since the input arrived (None if it never did). abs(): after the
        clock jumped back, an input from before the jump is stale too."""
        if self.steady_s is None:
            return None
        if stalled:
            return steady_s - self.steady_s
        return abs(ros_s - self.ros_s)
