"""`hfuzzy-nav excite`: a base (or --sim) driven with a safe voltage profile, recorded."""
from hfuzzy_nav.cli import options

HELP = 'drive a base (or --sim) with a safe voltage profile for identification, and record it'


def add_arguments(parser):
    # Unset, each of the three is the excitation node's (its schema default or --params).
    options.parameter_option(parser, '--profile', options.parameter('excitation', 'profile'))
    options.parameter_option(parser, '--amplitude-V', options.parameter('excitation', 'amplitude_V'),
                             dest='amplitude_V', type=float)
    options.parameter_option(parser, '--duration', options.parameter('excitation', 'duration_s'),
                             type=float)
    parser.add_argument('--record', metavar='DIR', help='record wheel_voltages, '
                        'wheel_voltages_applied and joint_states into this bag directory')
    parser.add_argument('--sim', action='store_true', help='start the simulated base too')
    parser.add_argument('--params', help='ROS parameter file (default '
                        'config/hfuzzy_nav.params.yaml); its /**/excitation section sets the '
                        'speed limits and joint names')
    parser.add_argument('--log-dir', help='where node logs go (default: a temporary directory)')


def run(args):
    from hfuzzy_nav.sysid.excite import excite_command
    excite_command(args.profile, args.amplitude_V, args.duration, args.record, args.sim,
                   params_file=args.params, log_dir=args.log_dir)
    return 0
