"""Robot and plant parameters, loaded and validated from config/robot.yaml."""
from dataclasses import dataclass, fields

from hfuzzy_nav.config import Section, config_dir, deep_merge, load_yaml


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


MOTOR_KEYS = {f.name for f in fields(MotorParams)}
ROBOT_KEYS = {f.name for f in fields(RobotParams)}
BBAR_CONVENTIONS = ('physical', 'paper_printed')


def default_robot_file():
    return config_dir() / 'robot.yaml'


def robot_from_dict(data, source):
    """Validate a robot mapping into RobotParams; errors name the key."""
    sec = Section(data, source)
    sec.check_known(ROBOT_KEYS)

    def motor(name):
        m = sec.section(name)
        m.check_known(MOTOR_KEYS)
        return MotorParams(
            armature_resistance_ohm=m.positive('armature_resistance_ohm'),
            armature_inductance_H=m.positive('armature_inductance_H'),
            back_emf_constant_Vs_per_rad=m.positive('back_emf_constant_Vs_per_rad'))

    nonneg = lambda k: sec.number(k, low=0.0)  # noqa: E731
    return RobotParams(
        wheel_radius_m=sec.positive('wheel_radius_m'),
        half_track_m=sec.positive('half_track_m'),
        com_offset_m=nonneg('com_offset_m'),
        body_mass_kg=sec.positive('body_mass_kg'),
        wheel_mass_kg=nonneg('wheel_mass_kg'),
        body_inertia_kgm2=sec.positive('body_inertia_kgm2'),
        wheel_axle_inertia_kgm2=nonneg('wheel_axle_inertia_kgm2'),
        wheel_diameter_inertia_kgm2=nonneg('wheel_diameter_inertia_kgm2'),
        payload_kg=nonneg('payload_kg'),
        gear_ratio=sec.positive('gear_ratio'),
        left_motor=motor('left_motor'),
        right_motor=motor('right_motor'),
        supply_voltage_V=sec.positive('supply_voltage_V'),
        viscous_friction_Nms_per_rad=nonneg('viscous_friction_Nms_per_rad'),
        coulomb_friction_Nm=nonneg('coulomb_friction_Nm'),
        coulomb_smoothing_radps=sec.positive('coulomb_smoothing_radps'),
        bbar_convention=sec.choice('bbar_convention', BBAR_CONVENTIONS),
        disturbance_force_N=nonneg('disturbance_force_N'),
        disturbance_torque_Nm=nonneg('disturbance_torque_Nm'),
        disturbance_frequency_hz=nonneg('disturbance_frequency_hz'),
        slope_rad=sec.number('slope_rad', low=-0.5, high=0.5),
        slope_downhill_direction_rad=sec.number('slope_downhill_direction_rad'),
        encoder_ticks_per_rev=sec.integer('encoder_ticks_per_rev', low=0),
        encoder_noise_std_rad=nonneg('encoder_noise_std_rad'),
        left_slip_ratio=sec.number('left_slip_ratio', low=0.0, high=0.9),
        right_slip_ratio=sec.number('right_slip_ratio', low=0.0, high=0.9),
        plant_step_s=sec.number('plant_step_s', low=1e-5, high=0.1),
        random_seed=sec.integer('random_seed'),
    )


def load_robot_dict(path=None, overrides=None):
    """The robot mapping from `path` (default config/robot.yaml), with overrides merged."""
    path = path or default_robot_file()
    data = load_yaml(path)
    if overrides:
        data = deep_merge(data, overrides)
    return data, str(path)


def load_robot(path=None, overrides=None):
    data, source = load_robot_dict(path, overrides)
    return robot_from_dict(data, source)
