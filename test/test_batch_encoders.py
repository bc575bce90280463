"""BatchEncoders against N scalar Encoders, bit for bit, and the scalar
encoders' block draws against one draw at a time.

`.venv/bin/python test/test_batch_encoders.py` prints the cost of a reading
at N = 1,000 and 10,000 (a benchmark, not a test)."""
import math
import time
from dataclasses import replace

import numpy as np
import pytest

from sim_plant.batch_encoders import BatchEncoders
from sim_plant.encoders import NOISE_BLOCK, Encoders
from hfuzzy_nav.core.robot import load_robot


def test_block_draws_are_the_stream_of_single_draws():
    one = np.random.default_rng(11)
    singles = [one.standard_normal() for _ in range(3 * NOISE_BLOCK + 5)]
    blocks = np.random.default_rng(11)
    drawn = np.concatenate([blocks.standard_normal(NOISE_BLOCK) for _ in range(4)])
    assert drawn[:len(singles)].tolist() == singles
    # And the scalar encoders read that stream, left then right.
    robot = replace(load_robot(), encoder_noise_std_rad=0.01, random_seed=11)
    enc = Encoders(robot)
    got = [x for _ in range(len(singles) // 2) for x in enc.read(0.0, 0.0)]
    assert got == [0.01 * z for z in singles[:len(got)]]


def mixed_robots():
    base = load_robot()
    return [
        base,                                                         # ideal
        replace(base, encoder_ticks_per_rev=512),                     # ticks only
        replace(base, encoder_noise_std_rad=0.002),                   # noise, seed 1
        replace(base, encoder_ticks_per_rev=1024, encoder_noise_std_rad=0.001, random_seed=5),
        replace(base, encoder_noise_std_rad=0.003),                   # seed 1 again
        replace(base, encoder_ticks_per_rev=100),
        replace(base, encoder_noise_std_rad=0.05, random_seed=123456),
        base,
    ]


def angles(k, n):
    lane = np.arange(n)
    left = 0.013 * k * (1 + 0.1 * lane) - 3.0 + np.sin(0.01 * k + lane)
    right = -0.011 * k * (1 + 0.07 * lane) + 2.0 * np.cos(0.02 * k - lane)
    return left, right


@pytest.mark.parametrize('seeds', [None, [None, 3, 4, 4, None, 9, 10, 11]])
def test_equals_scalar_encoders_bit_for_bit(seeds):
    robots = mixed_robots()
    batch = BatchEncoders(robots, seeds)
    scalar = [Encoders(r, None if seeds is None else s)
              for r, s in zip(robots, seeds or [None] * len(robots))]
    for k in range(3000):
        left, right = angles(k, len(robots))
        got_l, got_r = batch.read(left, right)
        want = [e.read(a, b) for e, a, b in zip(scalar, left.tolist(), right.tolist())]
        assert got_l.tolist() == [w[0] for w in want], k
        assert got_r.tolist() == [w[1] for w in want], k


@pytest.mark.parametrize('kind', ['ideal', 'ticks', 'noise', 'both'])
def test_uniform_batches_equal_scalar_encoders(kind):
    base = load_robot()
    robot = {'ideal': base, 'ticks': replace(base, encoder_ticks_per_rev=2048),
             'noise': replace(base, encoder_noise_std_rad=0.001),
             'both': replace(base, encoder_ticks_per_rev=2048, encoder_noise_std_rad=0.001)}[kind]
    seeds = [7 + i for i in range(5)]
    batch = BatchEncoders([robot] * 5, seeds)
    scalar = [Encoders(robot, s) for s in seeds]
    for k in range(1100):
        left, right = angles(k, 5)
        got_l, got_r = batch.read(left, right)
        want = [e.read(a, b) for e, a, b in zip(scalar, left.tolist(), right.tolist())]
        assert got_l.tolist() == [w[0] for w in want]
        assert got_r.tolist() == [w[1] for w in want]


def test_readings_are_fresh_arrays():
    batch = BatchEncoders([replace(load_robot(), encoder_noise_std_rad=0.01)] * 3)
    first = batch.read(np.zeros(3), np.zeros(3))
    kept = first[0].copy()
    batch.read(np.ones(3), np.ones(3))
    assert first[0].tolist() == kept.tolist()


def benchmark(sizes=(1_000, 10_000), reads=2000):
    """Print the cost of one BatchEncoders.read for a few mixes of lanes."""
    base = load_robot()

    def mixes(n):
        yield 'ideal', [base] * n, None
        yield '2048 ticks', [replace(base, encoder_ticks_per_rev=2048)] * n, None
        noisy = replace(base, encoder_ticks_per_rev=2048, encoder_noise_std_rad=0.001)
        yield 'ticks + noise, one seed', [noisy] * n, None
        yield 'ticks + noise, a seed per lane', [noisy] * n, list(range(n))
        yield 'half ticks + noise (own seeds), half ideal', \
            [noisy if i % 2 else base for i in range(n)], list(range(n))

    for n in sizes:
        for label, robots, seeds in mixes(n):
            enc = BatchEncoders(robots, seeds)
            left, right = np.linspace(-5, 5, n), np.linspace(3, -3, n)
            best = math.inf
            for _ in range(3):
                t0 = time.perf_counter()
                for _ in range(reads):
                    enc.read(left, right)
                best = min(best, (time.perf_counter() - t0) / reads)
            print(f'N={n:6d}  {best * 1e6:7.1f} us/read  {label}')


if __name__ == '__main__':
    benchmark()
