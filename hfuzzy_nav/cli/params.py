"""`hfuzzy-nav params`: the parameter tables of docs/nodes_and_parameters.md
checked against (or rewritten from) the schemas."""

HELP = "check (or --write) the parameter tables of docs/nodes_and_parameters.md against the schema"


def add_arguments(parser):
    parser.add_argument('--doc', help='the file to check or rewrite (default: the source '
                        'tree\'s docs/nodes_and_parameters.md)')
    parser.add_argument('--write', action='store_true', help='rewrite the tables in place')


def run(args):
    from hfuzzy_nav.reports.param_tables import params_command
    return params_command(args.doc, write=args.write)
