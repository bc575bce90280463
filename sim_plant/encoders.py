"""Wheel encoders: quantization to whole ticks and Gaussian angle noise.

The noise is numpy's default_rng(seed) standard normals, one per reading,
left then right, drawn NOISE_BLOCK at a time: the same stream as one draw per
reading, and the stream sim_plant/batch_encoders.py reproduces for N lanes."""
import math

import numpy as np

NOISE_BLOCK = 1024   # normals per refill: a Generator call every 512 readings


class Encoders:
    def __init__(self, robot, seed=None):
        ticks = robot.encoder_ticks_per_rev
        self.rad_per_tick = 2.0 * math.pi / ticks if ticks else 0.0
        self.noise_std_rad = robot.encoder_noise_std_rad
        self._rng = np.random.default_rng(robot.random_seed if seed is None else seed)
        self._normals = []
        self._next = 0

    def read(self, left_rad, right_rad):
        """(left, right) angles as the encoders report them, rad."""
        return self._one(left_rad), self._one(right_rad)

    def _one(self, angle):
        if self.rad_per_tick:
            angle = math.floor(angle / self.rad_per_tick) * self.rad_per_tick
        if self.noise_std_rad:
            if self._next == len(self._normals):
                self._normals = self._rng.standard_normal(NOISE_BLOCK).tolist()
                self._next = 0
            angle += self.noise_std_rad * self._normals[self._next]
            self._next += 1
        return angle
