"""The node graph, described once: each node's name, executable, module and
parameters (its own schema, the robot keys and the preset sections it
reads), and what one run of a scenario gives each node (parameters that
depend on the scenario and the preset, remaps under a namespace).
`hfuzzy-nav launch` and `launch/sim.launch.py` are both built from
`plan()`. Plain data: no rclpy here, so the launch file, the README's
tables and the tests read it without a ROS graph; and light (the presets
and the robot description, with numpy, are imported where they are used),
so the help of `hfuzzy-nav` takes its descriptions from here quickly."""
import re
from dataclasses import dataclass, field, fields
from pathlib import Path

from hfuzzy_nav.core.config import config_dir
from hfuzzy_nav.core.provenance import TOPIC as provenance_topic
from hfuzzy_nav.core.errors import ConfigError
from hfuzzy_nav.core.schema import Param, Schema, flatten, name_matches, nearest

PACKAGE = 'hfuzzy_nav'
MODES = ('position', 'velocity')
OVERLOAD_RATIO = 0.9   # achieved below this share of the requested real-time factor: behind
PARENT_PID_ENV = 'HFUZZY_NAV_PARENT_PID'   # set by a launcher: its nodes stop when it is gone
TEARDOWN_HUNG_EXIT = 3   # a node's exit status when DDS teardown hung after its cleanup (ros/common.py)
GRAPH_TOPICS = ['joint_states', 'ground_truth/odom', 'odom', 'cmd_vel', 'cmd_vel_in',
                'wheel_voltages', 'reference_path', 'followed_path', '/clock', '/tf', '/diagnostics']
JOINT_NAMES = (
    Param('left_joint', 'string', '', 'JointState name of the left wheel',
          default='left_wheel_joint', read_only=True),
    Param('right_joint', 'string', '', 'JointState name of the right wheel',
          default='right_wheel_joint', read_only=True),
)
MAX_WHEEL_SPEED = Param('max_wheel_speed_radps', 'double', 'rad/s', 'encoder readings implying a '
                        'faster wheel are dropped as glitches', default=200.0, low=1.0, high=1e4)
COMMAND_LIMITS = (
    Param('max_speed_mps', 'double', 'm/s', 'commands asking for a faster |v| are dropped',
          default=1.0, low=0.01, high=20.0),
    Param('max_rate_radps', 'double', 'rad/s', 'commands asking for a faster |w| are dropped',
          default=3.0, low=0.01, high=50.0),
)
STEERING_LIMITS = (
    Param('max_speed_mps', 'double', 'm/s', 'limit on |v| of every command sent (feed-forward '
          'included)', default=0.5, low=0.01, high=20.0),
    Param('cruise_speed_mps', 'double', 'm/s', 'the speed untimed paths are driven at (as '
          "Regulated Pure Pursuit's desired_linear_vel), at most max_speed_mps", default=0.3,
          low=0.01, high=20.0),
    Param('max_rate_radps', 'double', 'rad/s', 'limit on |w| of every command sent',
          default=2.0, low=0.01, high=50.0),
    Param('max_accel_mps2', 'double', 'm/s^2', 'limit on |dv/dt| of every command sent; the '
          'acceleration and braking of untimed paths', default=1.0, low=0.01, high=1000.0),
    Param('max_angular_accel_radps2', 'double', 'rad/s^2', 'limit on |dw/dt| of every command '
          'sent', default=4.0, low=0.01, high=10000.0),
    Param('max_lateral_accel_mps2', 'double', 'm/s^2', 'untimed paths slow in curves so that '
          '|v w| stays below this (Regulated Pure Pursuit style)', default=0.5, low=0.01,
          high=100.0),
)
MANAGED = Param('managed', 'bool', '', 'a lifecycle node that waits for configure and activate '
                '(Nav2 lifecycle manager); false: it activates itself', default=False,
                read_only=True)
# The paper's steering sends its commands unlimited, and the simulated scenario
# runs reproduce it: both launchers give the nodes of a scenario run these. The
# schema's defaults (and so the shipped params file) are a cautious robot's.
SCENARIO_LIMITS = {
    'fuzzy_steering': {'max_speed_mps': 3.0, 'max_rate_radps': 6.0, 'max_accel_mps2': 1000.0,
                       'max_angular_accel_radps2': 10000.0},
    'velocity_controller': {'max_speed_mps': 3.0, 'max_rate_radps': 6.0},
}
MAX_PATH_POSES = 100_000    # the most poses a reference path or follow_path goal may have
SHARED_INPUTS = Param('shared_inputs', 'string_array', '', 'input topics (as the node names '
                      'them) that may have several publishers; on any other, a second publisher '
                      'is a fault, and on commands and encoders it stops the robot',
                      default=[], read_only=True)
CMD_VEL_STAMPED = Param('cmd_vel_stamped', 'bool', '', 'cmd_vel is geometry_msgs/TwistStamped '
                        '(Jazzy diff_drive_controller) instead of Twist', default=False,
                        read_only=True)


MAX_DOMAIN_ID = 232   # the highest domain whose ports Fast DDS can compute (rmw's limit)


def domain_id_problem(environ):
    """Why ROS_DOMAIN_ID in environ cannot be used (one line), or None: unset or
    empty is domain 0; otherwise an integer 0..232. rcl itself reads `-1` as
    domain 0 and prints a traceback for `abc`."""
    value = environ.get('ROS_DOMAIN_ID', '').strip()
    if value == '':
        return None
    if not value.isdigit() or int(value) > MAX_DOMAIN_ID:
        return (f'ROS_DOMAIN_ID={environ["ROS_DOMAIN_ID"]!r}: must be an integer from 0 to '
                f'{MAX_DOMAIN_ID}')
    return None


def preset_names():
    """The built-in controller presets: the files of config/controllers/, sorted."""
    return sorted(p.stem for p in (config_dir() / 'controllers').glob('*.yaml'))


CONTROLLER = Param('controller', 'string', '', 'controller preset: '
                   + ', '.join([*preset_names(), 'or a path to a preset .yaml']),
                   default='paper', read_only=True)


def _pose(what):
    return (Param('initial_x_m', 'double', 'm', f'{what} start pose x', default=0.0,
                  low=-1e6, high=1e6, read_only=True),
            Param('initial_y_m', 'double', 'm', f'{what} start pose y', default=0.0,
                  low=-1e6, high=1e6, read_only=True),
            Param('initial_theta_rad', 'double', 'rad', f'{what} start heading', default=0.0,
                  low=-10.0, high=10.0, read_only=True))


def _frames(what):
    return (Param('frame_id', 'string', '', f'frame of the {what} pose (REP-105)', default='odom',
                  read_only=True),
            Param('child_frame_id', 'string', '', 'frame of the robot body (REP-105)',
                  default='base_link', read_only=True))


@dataclass(frozen=True)
class NodeEntry:
    name: str                     # node name and executable
    module: str                   # python -m target
    summary: str
    schema: Schema                # its own parameters
    robot_keys: tuple = ()        # robot description keys it reads (the plant: all)
    preset_sections: tuple = ()   # preset key prefixes it reads, with controller
    sim_time: bool = True         # False: the plant, which is the clock
    in_run: bool = True           # False: not part of a scenario run (plan() skips it)

    @property
    def executable(self):
        return self.name


NODES = (
    NodeEntry('diff_drive_sim', 'hfuzzy_nav.ros.diff_drive_sim',
              'the simulated robot: wheel_voltages in; joint_states, ground_truth/odom, /clock out',
              Schema('diff_drive_sim', [
                  SHARED_INPUTS,
                  Param('publish_period_s', 'double', 's', 'encoder and ground-truth period, '
                        'simulated', default=0.01, low=1e-3, high=1.0, read_only=True),
                  Param('real_time_factor', 'double', '', 'simulated seconds per wall second '
                        '(with publish_clock)', default=1.0, low=0.05, high=100.0, read_only=True),
                  Param('publish_clock', 'bool', '', 'publish /clock: the graph runs on simulated '
                        'time', default=True, read_only=True),
                  *_frames('ground-truth'),
                  *JOINT_NAMES,
                  *_pose('plant'),
                  Param('stats_file', 'string', '', 'write loop timing statistics (JSON) here at '
                        'shutdown; empty: none', default='', read_only=True),
                  Param('command_timeout_s', 'double', 's', 'wheel_voltages older than this '
                        '(simulated time) are stale: the motors get 0 V', default=0.2, low=0.01,
                        high=10.0),
              ]), robot_keys=('*',), sim_time=False),
    NodeEntry('odometry', 'hfuzzy_nav.ros.odometry',
              'dead reckoning: joint_states, pose_correction in; odom out',
              Schema('odometry', [
                  SHARED_INPUTS,
                  *_frames('odometry'),
                  *JOINT_NAMES,
                  *_pose('odometry'),
                  Param('publish_tf', 'bool', '', 'broadcast frame_id -> child_frame_id on /tf '
                        'with each odom message', default=True, read_only=True),
                  Param('map_frame_id', 'string', '', 'frame of pose_correction fixes: they move '
                        'map_frame_id -> frame_id on /tf, never odom itself (REP-105)',
                        default='map', read_only=True),
                  Param('correction_gain', 'double', '', 'weight of a pose_correction: 1 moves '
                        'the map pose to the fix', default=1.0, low=1e-3, high=1.0),
                  MAX_WHEEL_SPEED,
                  Param('max_gap_s', 'double', 's', 'readings further apart are a gap: its '
                        'travel is integrated as one exact arc and reported on /diagnostics; '
                        'stamps this far in the future are dropped', default=1.0,
                        low=0.01, high=60.0),
                  Param('restart_after', 'integer', '', 'after this many dropped readings in a '
                        'row, restart from the next (the encoders were reset)', default=5, low=1,
                        high=1000),
                  Param('pose_variance', 'double_array', 'm^2, rad^2', 'diagonal of the pose '
                        'covariance (x, y, z, roll, pitch, yaw)',
                        default=[1e-3, 1e-3, 1e6, 1e6, 1e6, 1e-3], low=0.0, high=1e12, length=6),
                  Param('twist_variance', 'double_array', '(m/s)^2, (rad/s)^2', 'diagonal of the '
                        'twist covariance (vx, vy, vz, wx, wy, wz)',
                        default=[1e-3, 1e6, 1e6, 1e6, 1e6, 1e-3], low=0.0, high=1e12, length=6),
              ]), robot_keys=('wheel_radius_m', 'half_track_m'), preset_sections=('odometry',)),
    NodeEntry('velocity_controller', 'hfuzzy_nav.ros.velocity_controller',
              'the PFLC and PFAC (or PI wheel loops): cmd_vel, joint_states in; wheel_voltages out',
              Schema('velocity_controller', [
                  SHARED_INPUTS,
                  CMD_VEL_STAMPED,
                  MANAGED,
                  Param('output', 'string', '', 'volts: [left_V, right_V] on wheel_voltages; duty: '
                        '[left, right] in [-1, 1] (volts / bus voltage) on wheel_commands, for a '
                        "ros2_control forward command controller's <controller>/commands",
                        default='volts', choices=('volts', 'duty'), read_only=True),
                  Param('battery_timeout_s', 'double', 's', 'a battery_state older than this is '
                        'ignored: duty cycles use supply_voltage_V', default=5.0, low=0.1,
                        high=3600.0),
                  Param('stop_on_zero_command', 'bool', '', 'a command of exactly v = w = 0 '
                        'gives 0 V at once (the motors brake through their windings)',
                        default=True),
                  Param('cmd_vel_timeout_s', 'double', 's', 'older commands are stale: the wheels '
                        'get 0 V', default=0.3, low=0.01, high=60.0),
                  Param('encoder_timeout_s', 'double', 's', 'no joint_states for this long (wall '
                        'clock): 0 V', default=0.1, low=0.01, high=60.0),
                  *COMMAND_LIMITS,
                  MAX_WHEEL_SPEED,
                  *JOINT_NAMES,
              ]), robot_keys=('wheel_radius_m', 'half_track_m', 'supply_voltage_V'),
              preset_sections=('sample_time_s', 'velocity_loops')),
    NodeEntry('fuzzy_steering', 'hfuzzy_nav.ros.fuzzy_steering',
              'the FS (or a baseline law): reference_path, odom, cmd_vel_in in; cmd_vel out',
              Schema('fuzzy_steering', [
                  SHARED_INPUTS,
                  Param('max_path_poses', 'integer', '', 'longer reference paths and follow_path '
                        'goals are refused, a path on reference_path from its length before it '
                        'is deserialized', default=MAX_PATH_POSES, low=2, high=MAX_PATH_POSES,
                        read_only=True),
                  Param('mode', 'string', '', 'position: track reference_path; velocity: relay '
                        'cmd_vel_in', default='position', choices=MODES),
                  Param('done_after_s', 'double', 's', 'a path is done this long after its last '
                        'pose stamp', default=2.0, low=0.0, high=600.0),
                  Param('frame_id', 'string', '', 'the odometry frame: odometry in another frame '
                        'is refused', default='odom', read_only=True),
                  Param('map_frame_id', 'string', '', 'paths in this frame are followed through '
                        'the latest map_frame_id -> frame_id on /tf; other frames are refused',
                        default='map', read_only=True),
                  Param('base_frame_id', 'string', '', 'frame of TwistStamped commands',
                        default='base_link', read_only=True),
                  Param('transform_timeout_s', 'double', 's', 'a map_frame_id -> frame_id on /tf '
                        'older than this (against the odometry stamp) is stale: map paths stop '
                        '(TF_ERROR); /tf_static never goes stale', default=1.0, low=0.01,
                        high=3600.0),
                  CMD_VEL_STAMPED,
                  MANAGED,
                  *STEERING_LIMITS,
                  Param('goal_tolerance_m', 'double', 'm', 'follow_path succeeds when the robot '
                        'is this close to the last pose once the reference has ended',
                        default=0.1, low=0.001, high=10.0),
                  Param('progress_timeout_s', 'double', 's', 'follow_path fails '
                        '(FAILED_TO_MAKE_PROGRESS) when the distance to the goal has not shrunk '
                        'by min_progress_m in this long', default=10.0, low=0.1, high=600.0),
                  Param('min_progress_m', 'double', 'm', 'see progress_timeout_s', default=0.05,
                        low=0.0, high=10.0),
              ]), preset_sections=('sample_time_s', 'steering')),
    NodeEntry('path_publisher', 'hfuzzy_nav.ros.path_publisher',
              "a scenario's reference on reference_path (and its profile on cmd_vel_in)",
              Schema('path_publisher', [
                  Param('scenario', 'string', '', 'built-in scenario name or path to a scenario '
                        '.yaml', default='s_curve', read_only=True),
                  Param('start_delay_s', 'double', 's', "the path's first stamp is this long after "
                        'publishing', default=1.0, low=0.0, high=600.0, read_only=True),
                  Param('sample_period_s', 'double', 's', "spacing of the path's pose stamps",
                        default=0.05, low=0.001, high=10.0, read_only=True),
                  Param('frame_id', 'string', '', 'frame of the path', default='odom',
                        read_only=True),
                  Param('min_subscribers', 'integer', '', 'wait for this many reference_path '
                        'subscribers before stamping the start', default=1, low=0, high=100,
                        read_only=True),
                  Param('profile_period_s', 'double', 's', 'period of the cmd_vel_in stream in '
                        'velocity mode', default=0.01, low=0.001, high=1.0, read_only=True),
              ])),
    NodeEntry('recorder', 'hfuzzy_nav.ros.recorder',
              'raw subscriptions to the graph\'s topics, written to a rosbag2 MCAP bag',
              Schema('recorder', [
                  Param('output', 'string', '', 'bag directory to create', default='bags/run',
                        read_only=True),
                  Param('topics', 'string_array', '', 'topics to record (relative names resolve '
                        'in the namespace)', default=list(GRAPH_TOPICS), read_only=True),
                  Param('flush_period_s', 'double', 's', 'flush the file this often: what a crash '
                        'can lose', default=0.5, low=0.05, high=10.0, read_only=True),
                  Param('queue_depth', 'integer', '', 'subscription history depth: absorbs bursts',
                        default=1000, low=1, high=100000, read_only=True),
                  Param('provenance', 'string', '', 'JSON object of strings: what the run is made '
                        'of (the launchers give hfuzzy_nav.robot, .controller, .scenario), kept '
                        "in the bag's custom_data and on the topic " + provenance_topic,
                        default='', read_only=True),
              ])),
    NodeEntry('excitation', 'hfuzzy_nav.ros.excitation',
              'a bounded voltage profile for identification: joint_states in; wheel_voltages out',
              Schema('excitation', [
                  Param('profile', 'string', '', 'steps: held levels; chirp: a frequency sweep; '
                        'prbs: seeded pseudo-random binary; each with common-mode (v) and '
                        'differential (w) parts', default='steps', choices=('steps', 'chirp', 'prbs'),
                        read_only=True),
                  Param('amplitude_V', 'double', 'V', 'bound on |left_V| and |right_V| (and no more '
                        'than supply_voltage_V)', default=3.0, low=0.0, high=24.0, low_open=True,
                        read_only=True),
                  Param('duration_s', 'double', 's', 'length of the profile; then 0 V and the node '
                        'exits', default=20.0, low=0.0, high=3600.0, low_open=True, read_only=True),
                  Param('differential_share', 'double', '', 'share of amplitude_V given to the '
                        'differential part (the rest is common-mode)', default=0.4, low=0.0,
                        high=0.95, low_open=True, read_only=True),
                  Param('hold_s', 'double', 's', 'steps: how long each level is held',
                        default=1.0, low=0.01, high=600.0, read_only=True),
                  Param('chirp_start_hz', 'double', 'Hz', 'chirp: start of the sweep', default=0.1,
                        low=0.001, high=20.0, read_only=True),
                  Param('chirp_end_hz', 'double', 'Hz', 'chirp: end of the sweep', default=2.0,
                        low=0.001, high=20.0, read_only=True),
                  Param('bit_s', 'double', 's', 'prbs: the bit period', default=0.2, low=0.01,
                        high=60.0, read_only=True),
                  Param('seed', 'integer', '', 'prbs: the seed of the sequence', default=0, low=0,
                        high=2 ** 31 - 1, read_only=True),
                  Param('sample_time_s', 'double', 's', 'wheel_voltages period (wall clock)',
                        default=0.01, low=0.001, high=1.0, read_only=True),
                  Param('max_speed_mps', 'double', 'm/s', 'a measured |v| above this stops the '
                        'profile: 0 V, latched', default=0.5, low=0.01, high=20.0, read_only=True),
                  Param('max_turn_radps', 'double', 'rad/s', 'a measured |w| above this stops the '
                        'profile: 0 V, latched', default=1.5, low=0.01, high=50.0, read_only=True),
                  Param('encoder_timeout_s', 'double', 's', 'no joint_states for this long (wall '
                        'clock), or none yet: 0 V', default=0.1, low=0.01, high=10.0,
                        read_only=True),
                  Param('min_subscribers', 'integer', '', 'wait for this many wheel_voltages '
                        'subscribers (the base, a recorder) before starting the profile',
                        default=1, low=0, high=100, read_only=True),
                  *JOINT_NAMES,
              ]), robot_keys=('wheel_radius_m', 'half_track_m', 'supply_voltage_V'), in_run=False),
)
BY_NAME = {n.name: n for n in NODES}


def node(name):
    return BY_NAME[name]


def default_params_file():
    return config_dir() / 'hfuzzy_nav.params.yaml'


@dataclass(frozen=True)
class GraphArgs:
    """What one run of the graph is made of: the launch file's arguments and
    the launcher's options, the same names in both."""
    scenario: str = 's_curve'
    controller: str = 'paper'
    namespace: str = ''
    params_file: str = ''            # '' = config/hfuzzy_nav.params.yaml
    real_time_factor: float = 1.0
    record: str = ''                 # a bag directory: start the recorder too
    min_subscribers: int = 1         # reference_path subscribers before the path starts
    stats_file: str = ''             # the plant's loop statistics (JSON)
    robot_file: str = ''             # a robot .yaml for every node (e.g. `identify`'s); '' = config/robot.yaml

    @classmethod
    def from_strings(cls, values):
        """GraphArgs from launch-argument strings (each field's type is its default's)."""
        kwargs = {}
        for f in fields(cls):
            if f.name in values:
                raw = values[f.name]
                kwargs[f.name] = type(f.default)(raw) if not isinstance(f.default, str) else raw
        return cls(**kwargs)


@dataclass(frozen=True)
class LaunchedNode:
    """One node of one run: what both launchers give it."""
    name: str
    module: str
    executable: str
    namespace: str
    params_files: tuple               # ROS parameter files, in order
    parameters: dict = field(default_factory=dict)   # then these, last one wins
    remaps: tuple = ()                # ((from, to), ...)
    phase: str = 'graph'              # graph, recorder or path: the order the launcher starts them


_NAMESPACE_TOKEN = re.compile(r'[A-Za-z_][A-Za-z0-9_]*')


def normalise_namespace(namespace):
    """'/robot1' from 'robot1', '/robot1/' or '/robot1'; ValueError for a name ROS refuses."""
    ns = namespace.strip('/')
    if ns and not all(_NAMESPACE_TOKEN.fullmatch(t) for t in ns.split('/')):
        raise ValueError(f'namespace {namespace!r}: use letters, digits and _ in /-separated '
                         'tokens that do not start with a digit')
    return '/' + ns if ns else ''


def plan(args, scenario):
    """The LaunchedNodes of one run of `scenario` (a loaded core.scenarios.Scenario)."""
    from hfuzzy_nav.core.robot import ROBOT_SCHEMA, load_robot_dict
    ns = normalise_namespace(args.namespace)
    params_file = args.params_file or str(default_params_file())
    remaps = _namespaced(ns, '/clock', '/tf', '/tf_static')   # several simulated robots, one domain
    x0, y0, th0 = (float(v) for v in scenario.initial_pose)
    pose = {'initial_x_m': x0, 'initial_y_m': y0, 'initial_theta_rad': th0}
    given = {
        'diff_drive_sim': dict(pose, real_time_factor=float(args.real_time_factor),
                               stats_file=args.stats_file,
                               **ROBOT_SCHEMA.check_flat(flatten(scenario.plant_overrides),
                                                         f'{scenario.source}: plant')),
        'odometry': dict(pose),
        'velocity_controller': dict(SCENARIO_LIMITS['velocity_controller']),
        'fuzzy_steering': dict(SCENARIO_LIMITS['fuzzy_steering'], mode=scenario.mode),
        'path_publisher': {'scenario': str(Path(scenario.source).resolve()),
                           'min_subscribers': int(args.min_subscribers)},
        'recorder': {'output': str(Path(args.record).resolve()) if args.record else '',
                     'provenance': provenance(args, scenario) if args.record else ''},
    }
    robot = {}
    if args.robot_file:   # every robot key its nodes read, from that file (checked whole)
        data, source = load_robot_dict(str(Path(args.robot_file).resolve()))
        robot = ROBOT_SCHEMA.check_tree(data, source)
    out = []
    for entry in NODES:
        if not entry.in_run:
            continue
        if entry.name == 'recorder' and not args.record:
            continue
        parameters = {'use_sim_time': entry.sim_time}
        if entry.preset_sections:
            parameters[CONTROLLER.name] = args.controller
        if robot and entry.robot_keys:
            keys = ROBOT_SCHEMA.names() if entry.robot_keys == ('*',) else entry.robot_keys
            parameters.update({k: robot[k] for k in keys if k in robot})
        parameters.update(given[entry.name])   # the scenario's plant overrides last
        phase = {'recorder': 'recorder', 'path_publisher': 'path'}.get(entry.name, 'graph')
        out.append(LaunchedNode(entry.name, entry.module, entry.executable, ns, (params_file,),
                                parameters, remaps, phase))
    return out


def provenance(args, scenario):
    """The recorder's provenance of a scenario run: the controller, the scenario,
    and the plant's robot (its file with the scenario's plant overrides), as JSON."""
    from hfuzzy_nav.core import provenance as prov
    from hfuzzy_nav.core.robot import ROBOT_SCHEMA, load_robot_dict
    data, source = load_robot_dict(args.robot_file or None, scenario.plant_overrides or None,
                                   f'{scenario.source}: plant')
    return prov.make(args.controller, Path(scenario.source).stem,
                     ROBOT_SCHEMA.check_tree(data, source))


@dataclass(frozen=True)
class RobotArgs:
    """What runs the controller on a real base (launch/robot.launch.py): the
    robot's geometry, bus and joint names are required (no silent default
    to the paper's robot); the rest has the drop-in defaults of a Jazzy
    stack (TwistStamped commands, volts out)."""
    wheel_radius_m: str
    half_track_m: str
    supply_voltage_V: str
    left_joint: str
    right_joint: str
    controller: str = 'paper'
    namespace: str = ''
    params_file: str = ''            # '' = none: the schema's defaults (cautious limits)
    cmd_vel_stamped: str = 'true'
    output: str = 'volts'
    managed: str = 'false'
    use_sim_time: str = 'false'


def robot_arg_params():
    """{RobotArgs field: the parameter it sets} of the checked arguments."""
    from hfuzzy_nav.core.robot import ROBOT_SCHEMA
    return {
        'wheel_radius_m': ROBOT_SCHEMA.by_name['wheel_radius_m'],
        'half_track_m': ROBOT_SCHEMA.by_name['half_track_m'],
        'supply_voltage_V': ROBOT_SCHEMA.by_name['supply_voltage_V'],
        'left_joint': JOINT_NAMES[0], 'right_joint': JOINT_NAMES[1],
        'controller': CONTROLLER, 'cmd_vel_stamped': CMD_VEL_STAMPED, 'managed': MANAGED,
    }


def _robot_value(name, raw):
    if name == 'output':
        return BY_NAME['velocity_controller'].schema.by_name['output'].check(raw, 'launch argument', name)
    if name == 'use_sim_time':
        param = Param('use_sim_time', 'bool', '', '', default=False)
        return param.check(_bool(raw, name), 'launch argument', name)
    param = robot_arg_params()[name]
    value = raw
    if param.kind == 'double':
        try:
            value = float(raw)
        except ValueError:
            raise ConfigError('launch argument', name, f'{raw!r} is not a number') from None
    elif param.kind == 'bool':
        value = _bool(raw, name)
    elif not str(raw).strip():
        raise ConfigError('launch argument', name, 'must not be empty')
    return param.check(value, 'launch argument', name)


def _bool(raw, name):
    text = str(raw).strip().lower()
    if text not in ('true', 'false'):
        raise ConfigError('launch argument', name, f'{raw!r}: use true or false')
    return text == 'true'


def plan_robot(args):
    """The LaunchedNodes that drive a real base: odometry, fuzzy_steering and
    velocity_controller; no simulator, no path publisher. Each argument is
    checked against its parameter (ConfigError naming it)."""
    v = {f.name: _robot_value(f.name, getattr(args, f.name)) for f in fields(RobotArgs)
         if f.name not in ('namespace', 'params_file')}
    if v['left_joint'] == v['right_joint']:
        raise ConfigError('launch argument', 'right_joint', f"{v['right_joint']!r} is also the "
                          'left_joint: the wheels need joints of their own')
    from hfuzzy_nav.core.presets import preset_path
    preset_path(v['controller'], 'launch argument controller')   # exists, or the reason
    ns = normalise_namespace(args.namespace)
    files = (args.params_file,) if args.params_file else ()
    robot = {k: v[k] for k in ('wheel_radius_m', 'half_track_m')}
    joints = {k: v[k] for k in ('left_joint', 'right_joint')}
    common = {'use_sim_time': v['use_sim_time'], CONTROLLER.name: v['controller']}
    given = {
        'odometry': dict(common, **robot, **joints),
        'fuzzy_steering': dict(common, cmd_vel_stamped=v['cmd_vel_stamped'], managed=v['managed']),
        'velocity_controller': dict(common, **robot, **joints, supply_voltage_V=v['supply_voltage_V'],
                                    cmd_vel_stamped=v['cmd_vel_stamped'], output=v['output'],
                                    managed=v['managed']),
    }
    remaps = _namespaced(ns, '/tf', '/tf_static')   # a robot's TF tree in its namespace (Nav2's way)
    return [LaunchedNode(BY_NAME[name].name, BY_NAME[name].module, BY_NAME[name].executable, ns,
                         files, parameters, remaps) for name, parameters in given.items()]


def _namespaced(ns, *topics):
    return tuple((t, f'{ns}{t}') for t in topics) if ns else ()


def every_parameter_name():
    """Every parameter some node of the graph declares, for spotting typos in a
    params file: node schemas, the robot description and the preset keys
    (families as patterns)."""
    from hfuzzy_nav.core.presets import PRESET_SCHEMA
    from hfuzzy_nav.core.robot import ROBOT_SCHEMA
    names = {CONTROLLER.name, 'use_sim_time'}
    sections = set()
    for entry in NODES:
        names.update(entry.schema.names())
        sections.update(entry.preset_sections)
    names.update(ROBOT_SCHEMA.names())
    names.update(n for n in PRESET_SCHEMA.names()
                 if any(n == s or n.startswith(s + '.') for s in sections))
    return names


def node_parameter_names(entry):
    """The names (families as patterns) `entry` declares."""
    from hfuzzy_nav.core.presets import PRESET_SCHEMA
    from hfuzzy_nav.core.robot import ROBOT_SCHEMA
    names = set(entry.schema.names()) | {'use_sim_time'}
    names.update(ROBOT_SCHEMA.names() if entry.robot_keys == ('*',) else entry.robot_keys)
    if entry.preset_sections:
        names.add(CONTROLLER.name)
        names.update(n for n in PRESET_SCHEMA.names()
                     if any(n == s or n.startswith(s + '.') for s in entry.preset_sections))
    return names


def check_params_file(data, source):
    """A ROS params file (parsed YAML) checked against the graph before any node
    starts: each section names nodes of the graph, each key is one the nodes it
    reaches declare (ROS would ignore the rest, a misspelt section included)."""
    if not isinstance(data, dict):
        raise ConfigError(source, 'file', 'must map node names to {ros__parameters: ...}')
    for section, body in data.items():
        name = str(section).rsplit('/', 1)[-1]
        if name not in ('**', '*') and name not in BY_NAME:
            raise ConfigError(source, str(section), 'names no node of the graph'
                              + nearest(name, list(BY_NAME)))
        if not isinstance(body, dict) or set(body) != {'ros__parameters'} \
                or not isinstance(body['ros__parameters'], dict):
            raise ConfigError(source, str(section), 'must hold exactly ros__parameters: {...}')
        known = every_parameter_name() if name in ('**', '*') else node_parameter_names(BY_NAME[name])
        for key, value in flatten(body['ros__parameters']).items():
            if not any(name_matches(k, key) for k in known):
                raise ConfigError(source, f'{section}.{key}', 'not a parameter of '
                                  + ('any node' if name in ('**', '*') else name) + nearest(key, known))
