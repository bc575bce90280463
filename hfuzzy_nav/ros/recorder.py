"""recorder: raw subscriptions (no deserialisation) to the graph's topics,
or the ones named, written to a rosbag2 MCAP bag. The file is flushed every
flush_period_s, so SIGKILL loses at most that much; SIGINT finalises the bag
and prints message counts per topic. The `provenance` it is given goes into
the bag twice: metadata.yaml's custom_data, and one std_msgs/String message
on PROVENANCE_TOPIC at the start (in a chunk: a repaired bag keeps it).
A write that fails (ENOSPC: the disk is full) stops the recording cleanly:
one line, the subscriptions dropped, the bag finalised if the disk still
takes its footer and metadata, else left for `bag repair --out`."""
import sys

from rclpy.clock import Clock, ClockType

from hfuzzy_nav.ros.common import HfuzzyNode, message_class, run
from hfuzzy_nav.core import provenance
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
        self.record_provenance(self.p['provenance'])
        self.wanted = [self.resolve_topic_name(t) for t in self.p['topics']]
        self.subs = {}
        self.failed = None               # the OSError that stopped the recording
        self.create_timer(0.2, self.discover, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.create_timer(self.p['flush_period_s'], self.flush,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.discover()

    def record_provenance(self, text):
        if not text:
            return
        try:
            data = provenance.parse(text)
        except ValueError as exc:
            raise StartupError(f'parameter provenance: {exc}') from None
        from rclpy.serialization import serialize_message
        from std_msgs.msg import String
        self.writer.custom_data = data
        info = self.writer.add_topic(provenance.TOPIC, 'std_msgs/msg/String')
        self.writer.write(info, self.get_clock().now().nanoseconds,
                          serialize_message(String(data=text)))

    def flush(self):
        if self.failed is None:
            try:
                self.writer.flush()
            except OSError as exc:
                self.write_failed(exc)

    def write_failed(self, exc):
        """Stop recording after a failed write (the disk is full): once."""
        if self.failed is not None:
            return
        self.failed = exc
        for sub in self.subs.values():
            if sub is not None:
                self.destroy_subscription(sub)
        self.get_logger().error(f'recording stopped: {exc.strerror or exc} writing '
                                f'{self.writer.file.path}; what was flushed before is kept')

    def discover(self):
        if self.failed is not None:
            return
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
            if self.failed is not None:
                return
            received = message_info.get('received_timestamp', 0)
            log_ns = clock.now().nanoseconds if sim_time or received <= 0 else received
            try:
                write(info, log_ns, data, message_info.get('source_timestamp', 0) or None)
            except OSError as exc:
                self.write_failed(exc)
        return on_message

    def finalise(self):
        counts = {t.name: t.count for t in self.writer.file.topics.values()}
        try:
            self.writer.close()
        except OSError as exc:
            self.failed = self.failed or exc
            print(f'the bag {self.writer.dir} was not finalised ({exc.strerror or exc}): '
                  f'`hfuzzy-nav bag repair {self.writer.dir} --out DIR` recovers what was '
                  'flushed', file=sys.stderr)
        stopped = f' before the recording stopped ({self.failed.strerror or self.failed})' \
            if self.failed is not None else ''
        print(f'recorded {sum(counts.values())} messages to {self.writer.dir}{stopped}',
              file=sys.stderr)
        for name, n in sorted(counts.items()):
            print(f'  {name:<32} {n:8d}', file=sys.stderr)
        missing = [t for t in self.wanted if t not in self.subs]
        if missing:
            print(f'  never published: {", ".join(missing)}', file=sys.stderr)


def main(args=None):
    return run(RecorderNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
