"""`hfuzzy-nav bench compute`: what the controller, the plant and the graph cost."""

HELP = 'fuzzy evaluation, plant step, real-time factors, graph latency, recorder throughput'


def add_arguments(parser):
    parser.add_argument('--out', default='bench', help='directory for compute.json/.txt')
    parser.add_argument('--json', help='write the figures here instead')
    parser.add_argument('--no-graph', action='store_true', help='skip the DDS figures')
    parser.add_argument('--batch-lanes', type=int, nargs='+', default=[1000, 10000], metavar='N',
                        help='lane counts of the batch simulator figures (default 1000 10000)')
    parser.add_argument('--graph-duration', type=float, default=60.0, help='seconds of graph run')


def run(args):
    from hfuzzy_nav.studies.bench import compute_command
    compute_command(args.out, json_path=args.json, graph=not args.no_graph,
                    graph_duration_s=args.graph_duration, batch_lanes=args.batch_lanes)
    return 0
