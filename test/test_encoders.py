import math
from dataclasses import replace

from sim_plant.encoders import Encoders
from hfuzzy_nav.core.robot import load_robot


def test_quantizes_to_whole_ticks():
    enc = Encoders(replace(load_robot(), encoder_ticks_per_rev=512))
    tick = 2 * math.pi / 512
    left, right = enc.read(10.5 * tick, -3.2 * tick)
    assert left == 10 * tick and right == -4 * tick


def test_noise_has_the_configured_spread_and_is_seeded():
    robot = replace(load_robot(), encoder_noise_std_rad=0.01)
    a = [Encoders(robot).read(1.0, 1.0)[0] - 1.0 for _ in range(1)]
    b = [Encoders(robot).read(1.0, 1.0)[0] - 1.0 for _ in range(1)]
    assert a == b  # same seed, same noise
    enc = Encoders(robot)
    errors = [enc.read(1.0, 1.0)[0] - 1.0 for _ in range(4000)]
    std = math.sqrt(sum(e * e for e in errors) / len(errors))
    assert 0.009 < std < 0.011


def test_ideal_encoders_pass_angles_through():
    assert Encoders(load_robot()).read(1.234, -5.0) == (1.234, -5.0)
