"""The robot's numbers as node parameters, defaulting to config/robot.yaml."""
from sim_plant.params import load_robot_dict

from ..errors import HfuzzyError
from ..params import ParamSpec
from .common import StartupError

DESCRIPTIONS = {
    'wheel_radius_m': 'driving wheel radius r, m',
    'half_track_m': 'half the distance between the driving wheels b, m',
    'supply_voltage_V': 'motor supply: voltages are clipped to +-this, V',
}


def robot_specs(*names):
    try:
        data, _ = load_robot_dict()
    except HfuzzyError as exc:
        raise StartupError(str(exc)) from None
    return [ParamSpec(n, float(data[n]), DESCRIPTIONS[n], low=1e-6, high=1e3) for n in names]
