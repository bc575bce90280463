"""`hfuzzy-nav params`: the README's parameter tables checked against (or rewritten from) the schemas."""

HELP = "check (or --write) the README's parameter tables against the schema"


def add_arguments(parser):
    parser.add_argument('--readme', help='the README to check or rewrite (default: the package\'s)')
    parser.add_argument('--write', action='store_true', help='rewrite the tables in place')


def run(args):
    from hfuzzy_nav.reports.param_tables import params_command
    return params_command(args.readme, write=args.write)
