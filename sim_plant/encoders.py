"""Wheel encoders: quantization to whole ticks and Gaussian angle noise.

The noise is numpy's default_rng(seed) standard normals, one per reading,
left then right, drawn NormalStream.BLOCK at a time (the same numbers as one
draw per reading; the batch simulator keeps a stream per lane)."""
import math

import numpy as np

from hfuzzy_nav.core.formula import formula


@formula
def encoder_reading(angle_rad, rad_per_tick, noise_std_rad, normal):
    """The angle an encoder reports: floored to whole ticks (rad_per_tick 0:
    ideal), plus noise_std_rad times the standard normal `normal`."""
    if rad_per_tick != 0.0:
        angle_rad = math.floor(angle_rad / rad_per_tick) * rad_per_tick
    if noise_std_rad != 0.0:
        angle_rad += noise_std_rad * normal
    return angle_rad


class NormalStream:
    """Standard normals of default_rng(seed), handed out one at a time."""

    BLOCK = 1024   # normals per Generator call

    def __init__(self, seed):
        self._rng = np.random.default_rng(seed)
        self._normals = []
        self._next = 0

    def next(self):
        if self._next == len(self._normals):
            self._normals = self._rng.standard_normal(self.BLOCK).tolist()
            self._next = 0
        self._next += 1
        return self._normals[self._next - 1]

    def block(self):
        """The next BLOCK normals at once (a stream read only this way)."""
        return self._rng.standard_normal(self.BLOCK)


def encoder_constants(robot):
    """(rad per tick (0: ideal), noise std in rad) of the robot's encoders."""
    ticks = robot.encoder_ticks_per_rev
    return (2.0 * math.pi / ticks if ticks else 0.0), robot.encoder_noise_std_rad


class Encoders:
    def __init__(self, robot, seed=None):
        self.rad_per_tick, self.noise_std_rad = encoder_constants(robot)
        self._stream = NormalStream(robot.random_seed if seed is None else seed)

    def read(self, left_rad, right_rad):
        """(left, right) angles as the encoders report them, rad."""
        noisy = self.noise_std_rad != 0.0
        nl = self._stream.next() if noisy else 0.0
        nr = self._stream.next() if noisy else 0.0
        return (encoder_reading(left_rad, self.rad_per_tick, self.noise_std_rad, nl),
                encoder_reading(right_rad, self.rad_per_tick, self.noise_std_rad, nr))
