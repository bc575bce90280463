"""`hfuzzy-nav bench calibrate`: the declared fit of paper_fitted to Fig. 8."""

HELP = 'the fit of paper_fitted to Fig. 8 (S-curve only) on its declared grid'


def add_arguments(parser):
    parser.add_argument('--out', default='bench', help='directory for calibration.md/.json')
    parser.add_argument('--write-preset', action='store_true',
                        help='write config/controllers/paper_fitted.yaml from the result')


def run(args):
    from hfuzzy_nav.studies.calibration import calibrate_command
    calibrate_command(args.out, write_preset=args.write_preset)
    return 0
