"""Excitation profiles for identifying a differential-drive base: wheel
voltages (left_V, right_V) over time, made of a common-mode part u_c (both
wheels alike: it drives v) and a differential part u_d (opposite: it drives
w), left = u_c - u_d, right = u_c + u_d. With |u_c| <= (1 - s) A and
|u_d| <= s A (s the differential share), |left|, |right| <= A always.

Three shapes, each deterministic (a function of t and its parameters):
`steps` holds levels from a fixed table for hold_s each, `chirp` sweeps
both parts through [start_hz, end_hz] (the differential part the other
way), `prbs` switches both parts between +1 and -1 at bit_s boundaries
from a seeded pseudo-random sequence. Every profile is 0 V from its end on.
No ROS here: the excitation node, the tests and the identification read it."""
import math
import random
from dataclasses import dataclass

PROFILES = ('steps', 'chirp', 'prbs')
MAX_AMPLITUDE_V = 24.0
MAX_DURATION_S = 3600.0
MAX_CHIRP_HZ = 20.0
# (common, differential) levels of `steps`, as shares of their bounds: each
# part alone, both in and out of phase, both signs.
STEP_LEVELS = ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0),
               (0.5, 0.5), (-0.5, 0.5), (0.5, -0.5), (-0.5, -0.5))


def _number(name, value, low, high, low_open=True):
    """`value` as a float within (low, high] (or [low, high]), else a ValueError naming it."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f'{name}: {value!r} is not a number') from None
    inside = (low < x if low_open else low <= x) and x <= high
    if not inside:   # NaN fails too
        bracket = '(' if low_open else '['
        raise ValueError(f'{name}: {value!r} is not in {bracket}{low:g}, {high:g}]')
    return x


@dataclass(frozen=True)
class Excitation:
    """One profile; `at(t_s)` gives (left_V, right_V), 0 V outside [0, duration_s)."""
    profile: str
    amplitude_V: float
    duration_s: float
    differential_share: float = 0.4   # s: the bound of u_d as a share of amplitude_V
    hold_s: float = 1.0               # steps: how long each level is held
    start_hz: float = 0.1             # chirp: the sweep
    end_hz: float = 2.0
    bit_s: float = 0.2                # prbs: the bit period
    seed: int = 0                     # prbs: the sequence

    def __post_init__(self):
        if self.profile not in PROFILES:
            raise ValueError(f'profile: {self.profile!r} is not one of {", ".join(PROFILES)}')
        _number('amplitude_V', self.amplitude_V, 0.0, MAX_AMPLITUDE_V)
        _number('duration_s', self.duration_s, 0.0, MAX_DURATION_S)
        _number('differential_share', self.differential_share, 0.0, 1.0)
        if self.differential_share >= 1.0:
            raise ValueError('differential_share: must be below 1 (no common-mode part left)')
        if self.profile == 'steps':
            _number('hold_s', self.hold_s, 0.0, MAX_DURATION_S)
            if self.duration_s < 2 * self.hold_s:
                raise ValueError(f'duration_s: {self.duration_s:g} s holds fewer than 2 levels of '
                                 f'hold_s {self.hold_s:g} s (both parts need one)')
        elif self.profile == 'chirp':
            _number('start_hz', self.start_hz, 0.0, MAX_CHIRP_HZ)
            _number('end_hz', self.end_hz, 0.0, MAX_CHIRP_HZ)
            if self.end_hz <= self.start_hz:
                raise ValueError(f'end_hz: {self.end_hz:g} must be above start_hz {self.start_hz:g}')
        else:
            _number('bit_s', self.bit_s, 0.0, MAX_DURATION_S)
            if self.duration_s < 4 * self.bit_s:
                raise ValueError(f'duration_s: {self.duration_s:g} s is fewer than 4 bits of '
                                 f'bit_s {self.bit_s:g} s')
            if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
                raise ValueError(f'seed: {self.seed!r} is not a non-negative integer')
            object.__setattr__(self, '_bits', self._prbs_bits())

    @property
    def common_bound_V(self):
        return (1.0 - self.differential_share) * self.amplitude_V

    @property
    def differential_bound_V(self):
        return self.differential_share * self.amplitude_V

    def parts(self, t_s):
        """(u_c, u_d) in volts at time t_s."""
        if not 0.0 <= t_s < self.duration_s:
            return 0.0, 0.0
        if self.profile == 'steps':
            c, d = STEP_LEVELS[int(t_s // self.hold_s) % len(STEP_LEVELS)]
        elif self.profile == 'chirp':
            # Linear sweeps: the common part from start_hz up, the differential from end_hz down.
            rise = (self.end_hz - self.start_hz) * t_s * t_s / (2.0 * self.duration_s)
            c = math.sin(2.0 * math.pi * (self.start_hz * t_s + rise))
            d = math.sin(2.0 * math.pi * (self.end_hz * t_s - rise))
        else:
            c, d = self._bits[min(int(t_s // self.bit_s), len(self._bits) - 1)]
        return c * self.common_bound_V, d * self.differential_bound_V

    def at(self, t_s):
        """(left_V, right_V) at time t_s."""
        c, d = self.parts(t_s)
        return c - d, c + d

    def sample(self, period_s):
        """[(t_s, left_V, right_V)] every period_s over [0, duration_s)."""
        _number('period_s', period_s, 0.0, self.duration_s)
        n = int(math.ceil(self.duration_s / period_s - 1e-9))
        return [(k * period_s, *self.at(k * period_s)) for k in range(n)]

    def _prbs_bits(self):
        """[(c, d)] of +-1 per bit: two sequences from one seeded generator,
        each flipped in its second half should it come out constant."""
        rng = random.Random(self.seed)
        n = int(math.ceil(self.duration_s / self.bit_s - 1e-9))
        seqs = []
        for _ in range(2):
            bits = [1.0 if rng.getrandbits(1) else -1.0 for _ in range(n)]
            if len(set(bits)) == 1:
                bits[n // 2:] = [-b for b in bits[n // 2:]]
            seqs.append(bits)
        return list(zip(*seqs))
