"""`hfuzzy-nav bench faults`: the fault campaign."""

HELP = 'the fault campaign: dead nodes, a killed launcher, hostile inputs (about 2 minutes)'


def add_arguments(parser):
    parser.add_argument('--out', default='bench', help='directory for faults.md/.json')


def run(args):
    from hfuzzy_nav.studies.bench import faults_command
    faults_command(args.out)
    return 0
