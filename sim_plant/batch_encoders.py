"""N lanes of sim_plant/encoders.py read at once, bit for bit.

`BatchEncoders(robots, seeds).read(left_rad, right_rad)` returns what N
scalar `Encoders(robot, seed).read` calls return: the angle floored to whole
ticks where a lane has ticks, plus std times the next normal of the lane's
own default_rng(seed) stream (left, then right) where it has noise. The
normals come NOISE_BLOCK per lane at a refill, one Generator call per lane
every NOISE_BLOCK / 2 readings, into a block whose rows are readings, so a
reading takes one contiguous row. Lanes that share a seed (robot.yaml's
random_seed by default) share a stream, so it is drawn once and gathered.
"""
import math

import numpy as np

from sim_plant.encoders import NOISE_BLOCK

REFILL_LANES = 64    # lanes drawn into a scratch block at once, then transposed in


def _lanes(mask):
    """None (no lane), slice(None) (every lane) or the indices of the lanes in mask."""
    if not mask.any():
        return None
    return slice(None) if mask.all() else np.nonzero(mask)[0]


class BatchEncoders:
    def __init__(self, robots, seeds=None):
        robots = list(robots)
        n = len(robots)
        seeds = [None] * n if seeds is None else list(seeds)
        if len(seeds) != n:
            raise ValueError(f'{len(seeds)} seeds for {n} robots')
        self.n = n
        ticks = np.array([r.encoder_ticks_per_rev for r in robots])
        tick = np.array([2.0 * math.pi / t if t else 0.0 for t in ticks])
        std = np.array([r.encoder_noise_std_rad for r in robots], dtype=float)
        self._quant = _lanes(tick != 0.0)
        self._tick = tick[self._quant] if self._quant is not None else None
        self._noisy = _lanes(std != 0.0)
        if self._noisy is None:
            return
        self._std = std[self._noisy]
        lane_seeds = [r.random_seed if s is None else s for r, s in zip(robots, seeds)]
        lane_seeds = [lane_seeds[i] for i in np.arange(n)[self._noisy]]
        # One stream per distinct seed; lanes with the same seed read the same normals.
        index = {}
        which = np.array([index.setdefault(s, len(index)) for s in lane_seeds])
        self._rngs = [np.random.default_rng(s) for s in index]
        self._which = None if len(index) == len(lane_seeds) else which
        self._block = np.empty((NOISE_BLOCK, len(self._rngs)))
        self._scratch = np.empty((min(REFILL_LANES, len(self._rngs)), NOISE_BLOCK))
        self._next = NOISE_BLOCK

    def _refill(self):
        """The next NOISE_BLOCK normals of every stream, a column each."""
        scratch, k = self._scratch, self._scratch.shape[0]
        for lo in range(0, len(self._rngs), k):
            rngs = self._rngs[lo:lo + k]
            for j, rng in enumerate(rngs):
                rng.standard_normal(out=scratch[j])
            self._block[:, lo:lo + len(rngs)] = scratch[:len(rngs)].T
        self._next = 0

    def _normals(self):
        if self._next == NOISE_BLOCK:
            self._refill()
        row = self._block[self._next]
        self._next += 1
        return row if self._which is None else row[self._which]

    def _one(self, angle):
        out = np.array(angle, dtype=float)
        if out.shape != (self.n,):
            raise ValueError(f'expected {self.n} angles, got shape {out.shape}')
        q = self._quant
        if q is not None:
            a = out if isinstance(q, slice) else out[q]
            np.divide(a, self._tick, out=a)
            np.floor(a, out=a)
            a *= self._tick
            if a is not out:
                out[q] = a
        if self._noisy is not None:
            noise = np.multiply(self._std, self._normals())
            if isinstance(self._noisy, slice):
                out += noise
            else:
                out[self._noisy] += noise
        return out

    def read(self, left_rad, right_rad):
        """(left, right) arrays of the angles as the encoders report them, rad."""
        return self._one(left_rad), self._one(right_rad)
