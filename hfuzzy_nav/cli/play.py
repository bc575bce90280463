"""`hfuzzy-nav play`: a bag published with its recorded timing and QoS."""
from hfuzzy_nav.cli import options

HELP = 'publish a bag with its recorded timing and QoS'


def add_arguments(parser):
    parser.add_argument('bag', help='bag directory (or .mcap file)')
    parser.add_argument('--rate', type=float, default=1.0, help='playback speed factor')
    parser.add_argument('--topics', nargs='+', help='only these topics')
    parser.add_argument('--remap', action='append', metavar='FROM:=TO', help='publish FROM on TO')
    parser.add_argument('--loop', action='store_true', help='play again and again')
    parser.add_argument('--clock', action='store_true', help='publish /clock from the bag time')
    parser.add_argument('--delay', type=float, default=1.0,
                        help='seconds at most to wait for subscribers first (it starts as soon '
                        'as every topic has one)')
    parser.add_argument('--force', action='store_true',
                        help='publish even on topics that live nodes already publish')
    options.add_strict(parser)


def run(args):
    from hfuzzy_nav.ros.player import play
    play(args.bag, rate=args.rate, topics=args.topics, remaps=args.remap, loop=args.loop,
         publish_clock=args.clock, delay_s=args.delay, strict=args.strict, force=args.force)
    return 0
