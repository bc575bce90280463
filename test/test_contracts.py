"""Steering laws and wheel-voltage controllers implement their written
protocols (core/contracts.py), and a retune carries a controller's memory
explicitly, with no attribute probing."""
import inspect

import pytest

from hfuzzy_nav.core.contracts import SteeringLaw, WheelVoltageController
from hfuzzy_nav.core.presets import BUILTIN_PRESETS, load_preset

ROBOT = dict(supply_V=24.0, wheel_radius_m=0.125, half_track_m=0.265)


def method_params(cls, name):
    return list(inspect.signature(getattr(cls, name)).parameters)[1:]


@pytest.mark.parametrize('preset', BUILTIN_PRESETS)
def test_every_presets_parts_implement_the_protocols(preset):
    p = load_preset(preset)
    law = p.make_steering()
    loops = p.make_velocity_controller(**ROBOT)
    assert isinstance(law, SteeringLaw) and isinstance(loops, WheelVoltageController)
    for name in ('set_reference', 'command'):
        assert method_params(type(law), name)[:len(method_params(SteeringLaw, name))] == \
            method_params(SteeringLaw, name), (preset, name)
    for name in ('step', 'reset', 'memory', 'restore'):
        assert method_params(type(loops), name) == method_params(WheelVoltageController, name)


@pytest.mark.parametrize('preset', ['enhanced', 'kanayama'])
def test_memory_restored_into_a_retuned_controller_continues_without_a_bump(preset):
    p = load_preset(preset)
    old = p.make_velocity_controller(**ROBOT)
    for k in range(50):
        old.step(0.5, 0.3, 0.01 * k, 0.005 * k)
    twin = p.make_velocity_controller(**ROBOT)
    twin.restore(old.memory())
    fresh = p.make_velocity_controller(**ROBOT)
    assert twin.step(0.5, 0.3, 0.4, 0.2) == old.step(0.5, 0.3, 0.4, 0.2)
    assert fresh.step(0.5, 0.3, 0.4, 0.2) != twin.step(0.5, 0.3, 0.4, 0.2)
    twin.reset()
    assert twin.memory() == p.make_velocity_controller(**ROBOT).memory()
