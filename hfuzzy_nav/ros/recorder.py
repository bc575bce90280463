"""recorder: raw subscriptions (no deserialisation) to the graph's topics,
or the ones named, written to a rosbag2 MCAP bag. The file is flushed every
flush_period_s, so SIGKILL loses at most that much; SIGINT finalises the bag
and prints message counts per topic."""
import sys

from rclpy.clock import Clock, ClockType

from hfuzzy_nav.ros.common import HfuzzyNode, message_class, run
from hfuzzy_nav.ros.graph import node
from hfuzzy_nav.ros.parameters import StartupError, refuse_unknown_overrides
from hfuzzy_nav.bags.bag import BagError, BagWriter
from hfuzzy_nav.ros.bag_qos import profile_to_dict, request_for_offers


class RecorderNode(HfuzzyNode):
    entry = node('recorder')

    def __init__(self):
        super().__init__()
        refuse_unknown_overrides(self)  # before the bag directory is created
        try:
            self.writer = BagWriter(self.p['output'])
        except (BagError, OSError) as exc:
            raise StartupError(f'parameter output: {exc}') from None
        self.wanted = [self.resolve_topic_name(t) for t in self.p['topics']]
        self.subs = {}
        self.create_timer(0.2, self.discover, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.create_timer(self.p['flush_period_s'], self.writer.flush,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.discover()

    def discover(self):
        types = dict(self.get_topic_names_and_types())
        for topic in self.wanted:
            if topic in self.subs or topic not in types:
                continue
            offers = [info.qos_profile for info in self.get_publishers_info_by_topic(topic)]
            if not offers:
                continue
            msgtype = types[topic][0]
            try:
                info = self.writer.add_topic(topic, msgtype, [profile_to_dict(q) for q in offers])
                msg_class = message_class(msgtype)
            except (BagError, ImportError, AttributeError) as exc:
                self.get_logger().error(f'cannot record {topic}: {exc}')
                self.subs[topic] = None
                continue
            self.subs[topic] = self.create_subscription(
                msg_class, topic, self._writer_for(info),
                request_for_offers(offers, self.p['queue_depth']), raw=True)
            self.get_logger().info(f'recording {topic} ({msgtype})')

    def _writer_for(self, info):
        """As rosbag2 records: the log time is the DDS receipt time (the clock's
        time at the callback on sim time), the publish time the publisher's
        source stamp, so a recorder that falls behind still keeps when each
        message was sent and received."""
        clock = self.get_clock()
        write = self.writer.write
        sim_time = self.get_parameter('use_sim_time').value

        def on_message(data, message_info):
            received = message_info.get('received_timestamp', 0)
            log_ns = clock.now().nanoseconds if sim_time or received <= 0 else received
            write(info, log_ns, data, message_info.get('source_timestamp', 0) or None)
        return on_message

    def finalise(self):
        self.writer.close()
        counts = {t.name: t.count for t in self.writer.file.topics.values()}
        print(f'recorded {sum(counts.values())} messages to {self.writer.dir}', file=sys.stderr)
        for name, n in sorted(counts.items()):
            print(f'  {name:<32} {n:8d}', file=sys.stderr)
        missing = [t for t in self.wanted if t not in self.subs]
        if missing:
            print(f'  never published: {", ".join(missing)}', file=sys.stderr)


def main(args=None):
    return run(RecorderNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
