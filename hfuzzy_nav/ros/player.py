"""`hfuzzy-nav play`: publish a bag's messages with their recorded timing
(scaled by a rate), their recorded QoS, optional remapping, looping, and an
optional /clock from the bag's time."""
import time

import rclpy
import yaml
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg

from hfuzzy_nav.bags.bag import BagReader, warn_stderr
from hfuzzy_nav.core.errors import HfuzzyError
from hfuzzy_nav.ros.conversions import s_to_stamp
from hfuzzy_nav.ros.common import message_class
from hfuzzy_nav.ros.qos import CLOCK_QOS
from hfuzzy_nav.ros.bag_qos import dict_to_profile

CLOCK_PERIOD_S = 0.01
# Discovery of live publishers on one machine, measured from a fresh process:
# their topics in 0.0-0.9 s on a loaded machine, their node names up to 2.9 s.
LIVE_CHECK_S = 1.0
NAME_WAIT_S = 3.0      # more, for the names of publishers already seen
UNKNOWN_NODE = '_NODE_NAME_UNKNOWN_'   # what rmw reports before a node's name is known


def parse_remaps(remaps):
    out = {}
    for r in remaps or ():
        if ':=' not in r:
            raise HfuzzyError(f'--remap {r}: expected FROM:=TO')
        a, b = r.split(':=', 1)
        out[a.strip()] = b.strip()
    return out


class Player(Node):
    def __init__(self, bag, context, rate=1.0, topics=None, remaps=None, publish_clock=False,
                 strict=False):
        super().__init__('bag_player', context=context)
        self.reader = BagReader(bag, strict=strict, warn=warn_stderr)
        self.rate = rate
        known = self.reader.topics
        if topics:
            unknown = [t for t in topics if t not in known]
            if unknown:
                raise HfuzzyError(f'{bag}: no topic {unknown[0]} in the bag; it has '
                                  f'{", ".join(sorted(known))}')
        self.topics = list(topics) if topics else sorted(known)
        if publish_clock and '/clock' in self.topics:
            self.topics.remove('/clock')  # replaced by the generated clock
        self.remaps = remaps or {}
        self.pubs = {}
        for topic in self.topics:
            msgtype, qos_text = known[topic]
            try:
                profiles = yaml.safe_load(qos_text) if qos_text else []
            except yaml.YAMLError:
                profiles = []
            qos = dict_to_profile(profiles[0] if profiles else {})
            try:
                cls = message_class(msgtype)
            except (ImportError, AttributeError, ValueError):
                raise HfuzzyError(f'{bag}: topic {topic} has a type this machine lacks: {msgtype}') from None
            self.pubs[topic] = self.create_publisher(cls, self.remaps.get(topic, topic), qos)
        self.clock_pub = self.create_publisher(ClockMsg, '/clock', CLOCK_QOS) if publish_clock else None

    def live_publishers(self):
        """{topic: [node names]} of the topics this player would publish on that
        other nodes publish already (a live graph: its robot would be driven);
        None for a node whose name is not discovered yet."""
        me = self.get_fully_qualified_name()
        out = {}
        pubs = list(self.pubs.values()) + ([self.clock_pub] if self.clock_pub else [])
        for pub in pubs:
            others = [None if i.node_name == UNKNOWN_NODE
                      else f"{i.node_namespace.rstrip('/')}/{i.node_name}"
                      for i in self.get_publishers_info_by_topic(pub.topic_name)]
            others = [n for n in others if n != me]
            if others:
                out[pub.topic_name] = sorted(set(others), key=lambda n: n or '')
        return out

    def play_once(self, executor, delay_s=1.0):
        """Publish everything once; returns the number of messages sent."""
        messages = self.reader.messages(self.topics)
        first = None
        wall0 = time.monotonic() + delay_s
        next_clock = 0.0
        sent = 0
        for m in messages:
            if first is None:
                first = m.log_time_ns
                executor.spin_once(timeout_sec=0.0)
                while time.monotonic() < wall0:  # give discovery time before the first message
                    executor.spin_once(timeout_sec=0.01)
            due = wall0 + (m.log_time_ns - first) * 1e-9 / self.rate
            while True:
                now = time.monotonic()
                if self.clock_pub is not None and now >= next_clock:
                    bag_t = first * 1e-9 + (now - wall0) * self.rate
                    self.clock_pub.publish(ClockMsg(clock=s_to_stamp(max(bag_t, first * 1e-9))))
                    next_clock = now + CLOCK_PERIOD_S
                if now >= due:
                    break
                time.sleep(min(due - now, CLOCK_PERIOD_S))
            self.pubs[m.topic].publish(m.data)
            sent += 1
        return sent


def play(bag, rate=1.0, topics=None, remaps=None, loop=False, publish_clock=False, delay_s=1.0,
         strict=False, force=False):
    """`hfuzzy-nav play`: publish the bag once (or until Ctrl-C with `loop`).
    It refuses (before the first message) to publish on topics that live nodes
    publish already, unless `force`."""
    remaps = parse_remaps(remaps)
    if not 0.01 <= rate <= 100.0:
        raise HfuzzyError(f'--rate: must be in [0.01, 100], got {rate}')
    if not 0.0 <= delay_s <= 60.0:
        raise HfuzzyError(f'--delay: must be in [0, 60] s, got {delay_s}')
    context = rclpy.Context()
    rclpy.init(context=context)
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    player = None
    try:
        player = Player(bag, context, rate=rate, topics=topics, remaps=remaps,
                        publish_clock=publish_clock, strict=strict)
        executor.add_node(player)
        # Discovery: until every publisher has a subscriber (or --delay is up),
        # and at least LIVE_CHECK_S, to see the live publishers too.
        start = time.monotonic()
        while True:
            executor.spin_once(timeout_sec=0.01)
            waited = time.monotonic() - start
            if waited < LIVE_CHECK_S:
                continue
            live = {} if force else player.live_publishers()
            unnamed = any(None in names for names in live.values())
            if live and unnamed and waited < LIVE_CHECK_S + NAME_WAIT_S:
                continue
            if live:
                said = {t: ', '.join(n or 'a node not yet named' for n in names)
                        for t, names in live.items()}
                raise HfuzzyError('refusing to publish onto a live graph: '
                                  + '; '.join(f'{t} (published by {said[t]})' for t in sorted(said))
                                  + '. Remap them (--remap FROM:=TO), pick --topics, or --force')
            if waited >= delay_s or all(p.get_subscription_count() > 0
                                        for p in player.pubs.values()):
                break
        delay_s = 0.0
        loops = 0
        while True:
            n = player.play_once(executor, delay_s=delay_s if loops == 0 else 0.0)
            loops += 1
            print(f'played {n} messages from {bag}' + (f' (loop {loops})' if loop else ''))
            if not loop or n == 0:
                break
        end = time.monotonic() + 0.5
        while time.monotonic() < end:  # let reliable deliveries finish
            executor.spin_once(timeout_sec=0.05)
    finally:
        if player is not None:
            player.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown(context=context)
