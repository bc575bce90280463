"""Wheel encoders: quantization to whole ticks and Gaussian angle noise."""
import math
import random


class Encoders:
    def __init__(self, robot, seed=None):
        ticks = robot.encoder_ticks_per_rev
        self.rad_per_tick = 2.0 * math.pi / ticks if ticks else 0.0
        self.noise_std_rad = robot.encoder_noise_std_rad
        self._rng = random.Random(robot.random_seed if seed is None else seed)

    def read(self, left_rad, right_rad):
        """(left, right) angles as the encoders report them, rad."""
        return self._one(left_rad), self._one(right_rad)

    def _one(self, angle):
        if self.rad_per_tick:
            angle = math.floor(angle / self.rad_per_tick) * self.rad_per_tick
        if self.noise_std_rad:
            angle += self._rng.gauss(0.0, self.noise_std_rad)
        return angle
