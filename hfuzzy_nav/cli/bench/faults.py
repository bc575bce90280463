"""`hfuzzy-nav bench faults`: the fault campaign."""

HELP = ('the fault campaign: dead nodes, a killed launcher, stalls, a restarted clock, '
        'second publishers, a huge path, hostile inputs (about 3.5 minutes)')


def add_arguments(parser):
    parser.add_argument('--out', default='bench', help='directory for faults.md/.json')


def run(args):
    from hfuzzy_nav.studies.bench import faults_command
    faults_command(args.out)
    return 0
