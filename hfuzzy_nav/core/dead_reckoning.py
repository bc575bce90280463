"""Dead reckoning from wheel encoders (eqs 21-23), with the correction by
an environmental sensor that the paper proposes."""
import math

INTEGRATIONS = ('euler', 'exact_arc')


def wrap_angle(a):
    """a wrapped into (-pi, pi]."""
    a = math.fmod(a + math.pi, 2.0 * math.pi)
    if a <= 0.0:
        a += 2.0 * math.pi
    return a - math.pi


def body_velocity(left_radps, right_radps, wheel_radius_m, half_track_m):
    """(v, w) from wheel speeds, eqs 21-22."""
    v = wheel_radius_m * (left_radps + right_radps) * 0.5
    w = wheel_radius_m * (right_radps - left_radps) / (2.0 * half_track_m)
    return v, w


class WheelRates:
    """Wheel speeds from successive encoder angles: the one place where
    encoder positions are differentiated (odometry, the velocity loops when
    joint_states carry no velocity, the simulated encoders)."""

    def __init__(self):
        self._last = None  # (left_rad, right_rad) of the previous reading

    def reset(self):
        self._last = None

    def update(self, left_rad, right_rad, dt_s):
        """(left_radps, right_radps) over the `dt_s` since the previous reading,
        or None for the first reading (or a repeated one, dt_s <= 0)."""
        last, self._last = self._last, (left_rad, right_rad)
        if last is None or dt_s <= 0.0:
            return None
        return (left_rad - last[0]) / dt_s, (right_rad - last[1]) / dt_s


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

    def update(self, left_rad, right_rad, dt_s):
        """Take one encoder reading `dt_s` after the previous one; returns (v, w).

        The first reading only sets the reference angles.
        """
        rates = self.rates.update(left_rad, right_rad, dt_s)
        if rates is None:
            return self.v_mps, self.w_radps
        self.left_radps, self.right_radps = rates
        v, w = body_velocity(self.left_radps, self.right_radps, self.r, self.b)
        self.integrate(v, w, dt_s)
        return v, w

    def integrate(self, v_mps, w_radps, dt_s):
        """Advance the pose by body velocities held over `dt_s`."""
        th = self.theta_rad
        dth = w_radps * dt_s
        if self.exact:
            half = 0.5 * dth
            chord = math.sin(half) / half if abs(half) > 1e-9 else 1.0
            ds = v_mps * dt_s * chord
            self.x_m += ds * math.cos(th + half)
            self.y_m += ds * math.sin(th + half)
        else:
            self.x_m += dt_s * v_mps * math.cos(th)
            self.y_m += dt_s * v_mps * math.sin(th)
        self.theta_rad = wrap_angle(th + dth)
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
