"""The robot description: the parameters of config/robot.yaml, declared once
(ROBOT_SCHEMA), validated into RobotParams. The plant reads all of it, the
controllers its geometry and supply."""
from dataclasses import dataclass

from hfuzzy_nav.core.config import config_dir, deep_merge, load_yaml
from hfuzzy_nav.core.errors import ConfigError
from hfuzzy_nav.core.schema import Param, Schema, unflatten


@dataclass(frozen=True)
class MotorParams:
    armature_resistance_ohm: float
    armature_inductance_H: float
    back_emf_constant_Vs_per_rad: float


@dataclass(frozen=True)
class RobotParams:
    wheel_radius_m: float
    half_track_m: float
    com_offset_m: float
    body_mass_kg: float
    wheel_mass_kg: float
    body_inertia_kgm2: float
    wheel_axle_inertia_kgm2: float
    wheel_diameter_inertia_kgm2: float
    payload_kg: float
    gear_ratio: float
    left_motor: MotorParams
    right_motor: MotorParams
    supply_voltage_V: float
    viscous_friction_Nms_per_rad: float
    coulomb_friction_Nm: float
    coulomb_smoothing_radps: float
    bbar_convention: str
    disturbance_force_N: float
    disturbance_torque_Nm: float
    disturbance_frequency_hz: float
    slope_rad: float
    slope_downhill_direction_rad: float
    encoder_ticks_per_rev: int
    encoder_noise_std_rad: float
    left_slip_ratio: float
    right_slip_ratio: float
    plant_step_s: float
    random_seed: int

    @property
    def carried_mass_kg(self):
        """m_c plus payload: the mass that sits at the centre of mass."""
        return self.body_mass_kg + self.payload_kg

    @property
    def total_mass_kg(self):
        """m = m_c + 2 m_w (+ payload)."""
        return self.carried_mass_kg + 2.0 * self.wheel_mass_kg

    @property
    def total_inertia_kgm2(self):
        """I = m_c d^2 + 2 m_w b^2 + I_c + 2 I_m (Fierro-Lewis)."""
        return (self.carried_mass_kg * self.com_offset_m ** 2
                + 2.0 * self.wheel_mass_kg * self.half_track_m ** 2
                + self.body_inertia_kgm2 + 2.0 * self.wheel_diameter_inertia_kgm2)


    @property
    def bbar_factor(self):
        """Bbar's factor over 1/r: 1 as physics has it, 2 as eq 15 is printed."""
        return 2.0 if self.bbar_convention == 'paper_printed' else 1.0


BBAR_CONVENTIONS = ('physical', 'paper_printed')


def _motor(side):
    key = f'{side}_motor.'
    return [
        Param(key + 'armature_resistance_ohm', 'double', 'ohm', f'R_a of the {side} motor (Table 4)',
              low=0.0, low_open=True, high=100.0, read_only=True),
        Param(key + 'armature_inductance_H', 'double', 'H', f'L_a of the {side} motor (Table 4)',
              low=0.0, low_open=True, high=1.0, read_only=True),
        Param(key + 'back_emf_constant_Vs_per_rad', 'double', 'V s/rad',
              f'K_e = K_t of the {side} motor (Table 4)', low=0.0, low_open=True, high=10.0,
              read_only=True),
    ]


def _p(name, unit, description, low=0.0, high=None, low_open=False, kind='double', **kw):
    return Param(name, kind, unit, description, low=low, high=high, low_open=low_open,
                 read_only=True, **kw)


# The robot and its simulated plant: every key of config/robot.yaml, whose
# values are the defaults. Read by the plant and by the controllers (geometry
# and supply), so the two agree unless an override says otherwise.
ROBOT_SCHEMA = Schema('Robot and plant (`config/robot.yaml`)', [
    _p('wheel_radius_m', 'm', 'r: driving wheel radius (Table 3)', low_open=True, high=5.0),
    _p('half_track_m', 'm', 'b: half the distance between the driving wheels (Table 3)',
       low_open=True, high=10.0),
    _p('com_offset_m', 'm', 'd: axle midpoint to centre of mass, along the heading (Table 3)',
       high=10.0),
    _p('body_mass_kg', 'kg', 'm_c: body mass (Table 3)', low_open=True, high=1e5),
    _p('wheel_mass_kg', 'kg', 'm_w: one driving wheel with its motor (Table 3)', high=1e4),
    _p('body_inertia_kgm2', 'kg m^2', 'I_c: body about the vertical axis through the centre '
       'of mass (Table 3)', low_open=True, high=1e5),
    _p('wheel_axle_inertia_kgm2', 'kg m^2', 'I_w: wheel about its axle (Table 3)', high=1e3),
    _p('wheel_diameter_inertia_kgm2', 'kg m^2', 'I_m: wheel about a diameter (Table 3)', high=1e3),
    _p('payload_kg', 'kg', 'point mass added at the centre of mass', high=1e5),
    _p('gear_ratio', '', 'r_g, wheel : rotor (Table 4)', low_open=True, high=1e4),
    *_motor('left'),
    *_motor('right'),
    _p('supply_voltage_V', 'V', 'battery voltage: each wheel voltage saturates at +-this',
       low_open=True, high=1000.0),
    _p('viscous_friction_Nms_per_rad', 'N m s/rad', 'viscous friction at each wheel axle',
       high=1e3),
    _p('coulomb_friction_Nm', 'N m', 'Coulomb friction at each wheel axle', high=1e3),
    _p('coulomb_smoothing_radps', 'rad/s', 'Coulomb friction is tanh(speed / this): no chatter '
       'at rest', low_open=True, high=100.0),
    Param('bbar_convention', 'string', '', 'physical: (1/r)[[1,1],[-b,b]]; paper_printed: eq 15 '
          'as printed, twice that', choices=BBAR_CONVENTIONS, read_only=True),
    _p('disturbance_force_N', 'N', 'amplitude of a sinusoidal force along the heading', high=1e5),
    _p('disturbance_torque_Nm', 'N m', 'amplitude of a sinusoidal yaw torque', high=1e5),
    _p('disturbance_frequency_hz', 'Hz', 'frequency of the disturbance', high=1e3),
    _p('slope_rad', 'rad', 'slope of the ground plane', low=-0.5, high=0.5),
    _p('slope_downhill_direction_rad', 'rad', 'world-frame direction gravity pulls towards',
       low=-10.0, high=10.0),
    _p('encoder_ticks_per_rev', 'ticks', 'encoder resolution; 0: ideal', kind='integer',
       high=10 ** 9),
    _p('encoder_noise_std_rad', 'rad', 'Gaussian noise on each encoder reading', high=10.0),
    _p('left_slip_ratio', '', 'longitudinal slip s: the wheel turns 1/(1-s) times what the '
       'ground needs', high=0.9),
    _p('right_slip_ratio', '', 'as left_slip_ratio, right wheel', high=0.9),
    _p('plant_step_s', 's', 'integration step; must divide the control period', low=1e-5,
       high=0.1),
    Param('random_seed', 'integer', '', 'seed of the encoder noise', low=0, high=2 ** 31 - 1,
          read_only=True),
])


def default_robot_file():
    return config_dir() / 'robot.yaml'


def robot_from_dict(data, source):
    """Validate a robot mapping (nested as in robot.yaml) into RobotParams; errors name the key."""
    return robot_from_flat(ROBOT_SCHEMA.check_tree(data, source), source)


def robot_from_flat(values, source):
    """RobotParams from checked {dotted key: value}; every key of the schema must be there."""
    for param in ROBOT_SCHEMA:
        if param.name not in values:
            raise ConfigError(source, param.name, 'missing')
    tree = unflatten(values)
    motors = {side: MotorParams(**tree[f'{side}_motor']) for side in ('left', 'right')}
    scalars = {k: v for k, v in tree.items() if not isinstance(v, dict)}
    return RobotParams(left_motor=motors['left'], right_motor=motors['right'], **scalars)


def load_robot_dict(path=None, overrides=None, overrides_source=None):
    """The robot mapping from `path` (default config/robot.yaml), with overrides
    merged; the source errors name (`overrides_source` when there are overrides)."""
    path = path or default_robot_file()
    data = load_yaml(path)
    if overrides:
        data = deep_merge(data, overrides)
    return data, (f'{path} with {overrides_source}' if overrides and overrides_source else str(path))


def load_robot(path=None, overrides=None, overrides_source=None):
    data, source = load_robot_dict(path, overrides, overrides_source)
    return robot_from_dict(data, source)
