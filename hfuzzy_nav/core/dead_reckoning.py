"""Dead reckoning from wheel encoders (eqs 21-23), with the correction by
an environmental sensor that the paper proposes."""
import math

from hfuzzy_nav.core.formula import formula

INTEGRATIONS = ('euler', 'exact_arc')


TWO_PI = 2.0 * math.pi


@formula
def wrap_angle(a):
    """a wrapped into (-pi, pi]: fmod(a + pi, 2 pi), moved up by 2 pi if <= 0,
    minus pi. The remainder is exact for |a + pi| < 4 pi (a subtraction of
    numbers within a factor 2); NaN and infinities give NaN."""
    a = a + math.pi
    if not -1e300 < a < 1e300:
        return math.nan
    if a >= TWO_PI or a <= -TWO_PI:
        a -= TWO_PI * int(a / TWO_PI)
    if a <= 0.0:
        a += TWO_PI
    return a - math.pi


@formula
def chord_factor(half_rad):
    """sin(h) / h for h half the turn of an arc: the chord over the arc's length.
    Below |h| = 0.01 its series to h^6 (the next term is under 3e-22), so that
    the common small turn costs no sine and no division; 1 at h = 0."""
    if abs(half_rad) < 0.01:
        h2 = half_rad * half_rad
        return 1.0 - h2 / 6.0 * (1.0 - h2 / 20.0 * (1.0 - h2 / 42.0))
    return math.sin(half_rad) / half_rad


@formula
def body_velocity(left_radps, right_radps, wheel_radius_m, half_track_m):
    """Eqs 21-22: (v, w) from wheel speeds."""
    v = wheel_radius_m * (left_radps + right_radps) * 0.5
    w = wheel_radius_m * (right_radps - left_radps) / (2.0 * half_track_m)
    return v, w


@formula
def integrate_pose(x_m, y_m, theta_rad, v_mps, w_radps, dt_s, exact_arc):
    """Eq 23: the pose advanced by (v, w) held over dt_s, with the heading of
    the start of the interval (Euler, as printed) or, with exact_arc, along
    the constant-(v, w) arc (exact for the encoder data)."""
    dth = w_radps * dt_s
    if exact_arc:
        half = 0.5 * dth
        ds = v_mps * dt_s * chord_factor(half)
        x_m += ds * math.cos(theta_rad + half)
        y_m += ds * math.sin(theta_rad + half)
    else:
        x_m += dt_s * v_mps * math.cos(theta_rad)
        y_m += dt_s * v_mps * math.sin(theta_rad)
    return x_m, y_m, wrap_angle(theta_rad + dth)


@formula(inline=False)
def odometry_step(left_rad, right_rad, last_left_rad, last_right_rad, dt_s, wheel_radius_m,
                  half_track_m, exact_arc, x_m, y_m, theta_rad):
    """One encoder reading dt_s after the previous one: wheel speeds by
    differences, eqs 21-22, eq 23. Returns (x, y, theta, v, w, left_radps, right_radps)."""
    left_radps = (left_rad - last_left_rad) / dt_s
    right_radps = (right_rad - last_right_rad) / dt_s
    v, w = body_velocity(left_radps, right_radps, wheel_radius_m, half_track_m)
    x_m, y_m, theta_rad = integrate_pose(x_m, y_m, theta_rad, v, w, dt_s, exact_arc)
    return x_m, y_m, theta_rad, v, w, left_radps, right_radps


class WheelRates:
    """Wheel speeds from successive encoder angles: the one place where
    encoder positions are differentiated (odometry, the velocity loops when
    joint_states carry no velocity, the simulated encoders)."""

    def __init__(self):
        self.last = None  # (left_rad, right_rad) of the previous reading
        self._last_stamp_s = None

    def reset(self):
        self.last = None
        self._last_stamp_s = None

    def update_stamped(self, t_s, left_rad, right_rad):
        """update() with the interval taken from the readings' stamps."""
        dt = 0.0 if self._last_stamp_s is None else t_s - self._last_stamp_s
        self._last_stamp_s = t_s
        return self.update(left_rad, right_rad, dt)

    def update(self, left_rad, right_rad, dt_s):
        """(left_radps, right_radps) over the `dt_s` since the previous reading,
        or None for the first reading (or a repeated one, dt_s <= 0)."""
        last, self.last = self.last, (left_rad, right_rad)
        if last is None or dt_s <= 0.0:
            return None
        return (left_rad - last[0]) / dt_s, (right_rad - last[1]) / dt_s


class EncoderGate:
    """What to do with each encoder reading, so that one glitch cannot corrupt
    odometry for good: `use` it, `bridge` to it, `skip` it, or `restart` from it.

    - use: the next reading, under max_gap_s after the last one used (one
      more than ARC_STEP_S after it is integrated as an exact arc: `as_arc`).
    - bridge: one after a gap of more than max_gap_s (a stalled node or
      driver). The angles are absolute, so the travel across the gap is known:
      odometry integrates it as one arc, and reports the gap.
    - skip: not finite, stamped more than max_gap_s ahead of the clock, not
      after the last one used, or moving a wheel faster than
      max_wheel_speed_radps: physically impossible.
    - restart: the first reading, or the restart_after-th skipped one in a
      row (the source was reset: its angles start again).

    A wheel's speed is its travel over the interval between the stamps, but
    over no more than the node's clock has passed since the last stamp used
    (`now_s`), or STEP_WINDOW_S, whichever is longer: a stamp cannot claim
    that more time passed than the clock did, so a forged interval cannot
    excuse a jump, while readings that arrive late (queued in a stopped
    process's socket) and then the live ones are judged by what really
    passed. Without now_s, over at most STEP_WINDOW_S."""

    USE, BRIDGE, SKIP, RESTART = 'use', 'bridge', 'skip', 'restart'
    STEP_WINDOW_S = 0.1
    # A step this long is a stall, not an encoder rate (5 periods at 100 Hz):
    # integrated as one exact arc like a gap, as the start's heading is far off.
    ARC_STEP_S = 0.05

    def __init__(self, max_wheel_speed_radps, max_gap_s, restart_after=5):
        self.max_speed = max_wheel_speed_radps
        self.max_gap_s = max_gap_s
        self.restart_after = restart_after
        self.last = None       # (t, left, right) of the last reading used
        self.skipped = 0

    def check(self, t_s, left_rad, right_rad, now_s=None):
        """(verdict, dt since the last reading used, reason for a skip, bridge or
        restart). now_s: the node's clock (None before sim time starts)."""
        verdict, reason, may_restart = self._judge(t_s, left_rad, right_rad, now_s)
        if verdict == self.SKIP:
            if not may_restart:   # NaN or future stamps: never a reading to restart from
                return verdict, 0.0, reason
            self.skipped += 1
            if self.skipped < self.restart_after:
                return verdict, 0.0, reason
            verdict, reason = self.RESTART, f'{self.skipped} readings in a row skipped ({reason})'
        dt = 0.0 if self.last is None or verdict == self.RESTART else t_s - self.last[0]
        self.last, self.skipped = (t_s, left_rad, right_rad), 0
        return verdict, dt, reason

    def as_arc(self, verdict, dt_s):
        """Whether the step of check()'s (verdict, dt) is integrated as one exact
        arc: a bridged gap, or a step longer than ARC_STEP_S."""
        return verdict == self.BRIDGE or (verdict == self.USE and dt_s > self.ARC_STEP_S)

    def _judge(self, t, left, right, now):
        """(verdict, reason, whether a run of such skips may restart from one)."""
        if not (math.isfinite(left) and math.isfinite(right) and math.isfinite(t)):
            return self.SKIP, 'NaN or infinite value', False
        if now is not None and t > now + self.max_gap_s:   # sim time may lag: not tighter
            return self.SKIP, f'stamped {t - now:.3g} s in the future', False
        if self.last is None:
            return self.RESTART, '', True
        dt = t - self.last[0]
        if dt <= 0.0:
            return self.SKIP, 'stamp not after the previous reading', True
        passed = self.STEP_WINDOW_S if now is None else max(self.STEP_WINDOW_S, now - self.last[0])
        over = dt if dt < passed else passed
        speed = max(abs(left - self.last[1]), abs(right - self.last[2])) / over
        if speed > self.max_speed:
            return self.SKIP, f'implies a wheel speed of {speed:.3g} rad/s', True
        if dt > self.max_gap_s:
            return self.BRIDGE, f'a gap of {dt:.3g} s bridged', True
        return self.USE, '', True


class DeadReckoning:
    """Pose from successive encoder angles.

    `euler` is eq 23 as printed (heading of the start of the interval);
    `exact_arc` integrates the constant-(v, w) arc of each interval, which
    is exact for the encoder data and drifts far less.
    """

    def __init__(self, wheel_radius_m, half_track_m, integration='euler', x_m=0.0, y_m=0.0,
                 theta_rad=0.0):
        if integration not in INTEGRATIONS:
            raise ValueError(f'integration must be one of {INTEGRATIONS}, got {integration!r}')
        self.r, self.b = wheel_radius_m, half_track_m
        self.exact = integration == 'exact_arc'
        self.x_m, self.y_m, self.theta_rad = x_m, y_m, theta_rad
        self.v_mps = self.w_radps = 0.0
        self.left_radps = self.right_radps = 0.0
        self.rates = WheelRates()

    def reset(self, x_m=0.0, y_m=0.0, theta_rad=0.0):
        self.x_m, self.y_m, self.theta_rad = x_m, y_m, theta_rad
        self.v_mps = self.w_radps = 0.0
        self.rates.reset()

    def update(self, left_rad, right_rad, dt_s, exact_arc=None):
        """Take one encoder reading `dt_s` after the previous one; returns (v, w).
        exact_arc overrides the integration for this step (a gap is bridged
        with the exact arc: the heading of its start would be far off).

        The first reading (or one with dt_s <= 0) only sets the reference angles.
        """
        last = self.rates.last
        self.rates.last = (left_rad, right_rad)
        if last is None or dt_s <= 0.0:
            return self.v_mps, self.w_radps
        (self.x_m, self.y_m, self.theta_rad, self.v_mps, self.w_radps, self.left_radps,
         self.right_radps) = odometry_step(left_rad, right_rad, last[0], last[1], dt_s, self.r,
                                           self.b, self.exact if exact_arc is None else exact_arc,
                                           self.x_m, self.y_m, self.theta_rad)
        return self.v_mps, self.w_radps

    def integrate(self, v_mps, w_radps, dt_s):
        """Advance the pose by body velocities held over `dt_s`."""
        self.x_m, self.y_m, self.theta_rad = integrate_pose(
            self.x_m, self.y_m, self.theta_rad, v_mps, w_radps, dt_s, self.exact)
        self.v_mps, self.w_radps = v_mps, w_radps

    def correct(self, x_m, y_m, theta_rad, gain=1.0):
        """Pull the estimate towards an environmental sensor's pose.

        gain 1 replaces the estimate (the paper's "provides information to
        correct the estimate"); a gain below 1 blends for noisy sensors.
        """
        if not 0.0 < gain <= 1.0:
            raise ValueError(f'correction gain must be in (0, 1], got {gain}')
        self.x_m += gain * (x_m - self.x_m)
        self.y_m += gain * (y_m - self.y_m)
        self.theta_rad = wrap_angle(self.theta_rad + gain * wrap_angle(theta_rad - self.theta_rad))
