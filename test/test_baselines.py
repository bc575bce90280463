"""The baselines: each tracks the circle it was tuned for (so a loss of the
fuzzy controller against it is a fair loss), and each law does what its
paper says."""
import json
import math
import subprocess
import sys

import pytest

from hfuzzy_nav.core.baselines import KanayamaSteering, PIWheelController, PurePursuitSteering
from hfuzzy_nav.core.presets import load_preset
from hfuzzy_nav.core.reference import PathReference, SampledReference, SegmentPath, TrapezoidSpeed, line
from hfuzzy_nav.core.scenarios import load_scenario
from hfuzzy_nav.sim.simulate import run_closed_loop
from ros_harness import ROOT
from hfuzzy_nav.core.robot import load_robot


@pytest.mark.parametrize('controller', ['kanayama', 'pure_pursuit'])
def test_baseline_tracks_the_circle_it_was_tuned_for(controller):
    m = run_closed_loop(load_scenario('circle'), load_preset(controller), load_robot()).metrics
    assert m['max_position_error_m'] < 0.02
    assert m['max_orientation_error_rad'] < 0.05
    assert m['v_rms_error_mps'] < 0.02


def test_kanayama_law():
    k = KanayamaSteering(k_x_per_s=1.5, k_y_per_m2=4.0, k_theta_per_m=4.0)
    assert k.command(0, 0, 0, 0, 0, 0, 0.5, 0.2) == pytest.approx((0.5, 0.2))
    v, w = k.command(0, 0, 0, 0.1, 0.05, 0.2, 0.5, 0.0)
    assert v == pytest.approx(0.5 * math.cos(0.2) + 1.5 * 0.1)
    assert w == pytest.approx(0.5 * (4.0 * 0.05 + 4.0 * math.sin(0.2)))


def straight(length=10.0):
    ref = PathReference(SegmentPath([line(length)]), TrapezoidSpeed(length, 0.5, 0.5))
    return SampledReference.from_reference(ref, 0.05)


def test_pure_pursuit_steers_back_to_the_path_and_regulates_speed():
    pp = PurePursuitSteering(1.0, 0.25, 0.9, 0.5, 1.5, 1.2)
    pp.set_reference(straight())
    v, w = pp.command(1.0, -0.2, 0.0, 1.0, 0.0, 0.0, 0.5, 0.0)   # right of the path
    assert w > 0.0 and 0.0 < v <= 0.5
    v_turn, w_turn = pp.command(1.0, 0.0, -0.8, 1.0, 0.0, 0.0, 0.5, 0.0)  # on it, heading off
    assert w_turn > 0.0 and v_turn < 0.9 * 0.5   # a tight turn back: curvature-regulated speed
    v_lag, _ = pp.command(0.8, 0.0, 0.0, 1.0, 0.0, 0.0, 0.5, 0.0)
    assert v_lag > 0.5  # behind the timed reference: catches up


def test_pi_wheel_loops_map_to_wheels_and_saturate_without_windup():
    pi = PIWheelController(1.5, 15.0, 1.13, 0.125, 0.265, 24.0, 0.01)
    left, right = pi.step(0.5, 0.0, 0.5, 0.0)
    assert left == pytest.approx(right) == pytest.approx(1.13 * 0.5 / 0.125)
    for _ in range(500):
        left, right = pi.step(10.0, 0.0, 0.0, 0.0)
    assert left == right == 24.0 and pi.integral_V[0] <= 24.0


def test_baselines_are_selectable_on_the_command_line(tmp_path):
    out = subprocess.run([sys.executable, '-m', 'hfuzzy_nav.cli', 'sim', 's_curve', '--controller',
                          'kanayama', '--json', tmp_path / 'k.json'], capture_output=True, text=True,
                         cwd=ROOT, timeout=60)
    assert out.returncode == 0, out.stderr
    assert json.loads((tmp_path / 'k.json').read_text())['max_position_error_m'] < 0.05
