"""`hfuzzy-nav bench ablation`: enhanced's additions one at a time."""

HELP = ("enhanced's additions each added to paper and removed from enhanced, on every scenario "
        'and perturbation')


def add_arguments(parser):
    parser.add_argument('--out', default='bench', help='directory for ablation.md/.json/.png')
    parser.add_argument('--json', help='write the JSON here instead')


def run(args):
    from hfuzzy_nav.studies.ablation import ablation_command
    ablation_command(args.out, json_path=args.json)
    return 0
