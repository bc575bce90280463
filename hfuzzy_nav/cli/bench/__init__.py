"""`hfuzzy-nav bench WHICH`: one module per benchmark, as one per command
above: each gives HELP, add_arguments(parser) and run(args)."""
from hfuzzy_nav.cli import options
from hfuzzy_nav.cli.bench import ablation, calibrate, compute, control, faults, sensitivity, tuned

HELP = 'benchmarks: robustness matrix, compute costs'
SUBCOMMANDS = {   # in the order of the help
    'control': control,
    'compute': compute,
    'faults': faults,
    'sensitivity': sensitivity,
    'ablation': ablation,
    'calibrate': calibrate,
    'tuned': tuned,
}


def add_arguments(parser):
    options.add_commands(parser, SUBCOMMANDS, dest='bench_command', metavar='WHICH')


def run(args):
    return SUBCOMMANDS[args.bench_command].run(args)
