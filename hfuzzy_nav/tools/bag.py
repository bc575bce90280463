"""rosbag2 bags in MCAP, without rosbag2: writing (crash-safe: small chunks,
flushed often), reading, and repairing a bag left without its footer or its
metadata.yaml. No rclpy in here; messages stay CDR bytes until decoded with
rosbags' typestore."""
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap.records import Channel, Message, Schema
from mcap.writer import Writer as McapWriter

from hfuzzy_nav.core.errors import HfuzzyError

METADATA_FILE = 'metadata.yaml'
BAG_VERSION = 9
INFINITE_DURATION = {'sec': 9223372036, 'nsec': 854775807}   # RMW_DURATION_INFINITE
DEFAULT_QOS = {'history': 'keep_last', 'depth': 10, 'reliability': 'reliable',
               'durability': 'volatile', 'deadline': INFINITE_DURATION,
               'lifespan': INFINITE_DURATION, 'liveliness': 'automatic',
               'liveliness_lease_duration': INFINITE_DURATION,
               'avoid_ros_namespace_conventions': False}


class BagError(HfuzzyError):
    """A bag is missing, corrupt or incomplete."""


_typestore = None


def typestore():
    """The ROS 2 Jazzy message definitions (rosbags); their RIHS01 hashes equal rclpy's."""
    global _typestore
    if _typestore is None:
        from rosbags.typesys import Stores, get_typestore
        _typestore = get_typestore(Stores.ROS2_JAZZY)
    return _typestore


class _NoAliases(yaml.SafeDumper):
    def ignore_aliases(self, data):
        return True


def qos_yaml(profiles):
    """The offered_qos_profiles string rosbag2 Jazzy writes (version 9 enums as words)."""
    return yaml.dump([dict(DEFAULT_QOS, **p) for p in profiles], Dumper=_NoAliases, sort_keys=False)


@dataclass
class TopicInfo:
    name: str
    msgtype: str
    qos_profiles: str = ''
    type_hash: str = ''
    count: int = 0
    channel_id: int = 0


@dataclass
class BagFile:
    path: Path
    start_ns: int = None
    end_ns: int = None
    count: int = 0
    topics: dict = field(default_factory=dict)

    def seen(self, topic, t_ns):
        self.count += 1
        topic.count += 1
        self.start_ns = t_ns if self.start_ns is None else min(self.start_ns, t_ns)
        self.end_ns = t_ns if self.end_ns is None else max(self.end_ns, t_ns)


def mcap_name(bag_dir):
    """`<name>_0.mcap`: the name `ros2 bag reindex` looks for."""
    return f'{Path(bag_dir).name}_0.mcap'


class BagWriter:
    """Writes a rosbag2 directory: `<name>_0.mcap` plus `metadata.yaml` on close.

    Chunks are at most 32 KiB; call `flush()` periodically (the recorder
    does, every 0.5 s): a process killed with SIGKILL loses only what came
    after the last flush, and `repair` recovers the rest.
    """

    def __init__(self, bag_dir, chunk_size=32 * 1024, overwrite=False):
        self.dir = Path(bag_dir)
        if self.dir.exists() and any(self.dir.iterdir()) and not overwrite:
            raise BagError(f'{self.dir}: already exists and is not empty')
        self.dir.mkdir(parents=True, exist_ok=True)
        self.file = BagFile(self.dir / mcap_name(self.dir))
        self.stream = open(self.file.path, 'wb')
        self.writer = McapWriter(self.stream, chunk_size=chunk_size)
        self.writer.start(profile='ros2', library='hfuzzy_nav')
        self.schemas = {}
        self.closed = False

    def add_topic(self, name, msgtype, qos_profiles=(), type_hash=None):
        """Register a topic; returns its TopicInfo (pass it to `write`)."""
        if name in self.file.topics:
            return self.file.topics[name]
        ts = typestore()
        if msgtype not in ts.types:
            raise BagError(f'{name}: unknown message type {msgtype}')
        if msgtype not in self.schemas:
            text = ts.generate_msgdef(msgtype, ros_version=2)[0]
            self.schemas[msgtype] = self.writer.register_schema(msgtype, 'ros2msg', text.encode())
        info = TopicInfo(name, msgtype, qos_yaml(qos_profiles) if qos_profiles else qos_yaml([{}]),
                         type_hash or ts.hash_rihs01(msgtype))
        info.channel_id = self.writer.register_channel(
            name, 'cdr', self.schemas[msgtype],
            {'offered_qos_profiles': info.qos_profiles, 'topic_type_hash': info.type_hash})
        self.file.topics[name] = info
        return info

    def write(self, topic, log_time_ns, data, publish_time_ns=None):
        self.writer.add_message(topic.channel_id, log_time=log_time_ns, data=bytes(data),
                                publish_time=publish_time_ns or log_time_ns, sequence=topic.count)
        self.file.seen(topic, log_time_ns)

    def flush(self):
        self.writer.flush()  # ends the chunk in progress and flushes the file

    def close(self):
        if self.closed:
            return
        self.closed = True
        self.writer.finish()
        self.stream.close()
        write_metadata(self.dir, [self.file])


def write_metadata(bag_dir, files):
    start = min((f.start_ns for f in files if f.start_ns is not None), default=0)
    end = max((f.end_ns for f in files if f.end_ns is not None), default=0)
    topics = {}
    for f in files:
        for t in f.topics.values():
            entry = topics.setdefault(t.name, {'topic_metadata': {
                'name': t.name, 'type': t.msgtype, 'serialization_format': 'cdr',
                'offered_qos_profiles': t.qos_profiles, 'type_description_hash': t.type_hash},
                'message_count': 0})
            entry['message_count'] += t.count
    info = {
        'version': BAG_VERSION,
        'storage_identifier': 'mcap',
        'duration': {'nanoseconds': end - start},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': sum(f.count for f in files),
        'topics_with_message_count': list(topics.values()),
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [f.path.name for f in files],
        'files': [{'path': f.path.name,
                   'starting_time': {'nanoseconds_since_epoch': f.start_ns or 0},
                   'duration': {'nanoseconds': (f.end_ns or 0) - (f.start_ns or 0)},
                   'message_count': f.count} for f in files],
        'custom_data': {},
        'ros_distro': 'jazzy',
    }
    text = yaml.safe_dump({'rosbag2_bagfile_information': info}, sort_keys=False)
    (Path(bag_dir) / METADATA_FILE).write_text(text)


@dataclass
class BagMessage:
    topic: str
    msgtype: str
    log_time_ns: int
    data: bytes
    publish_time_ns: int = 0


class BagReader:
    """A complete bag (metadata.yaml and an MCAP file with its summary)."""

    def __init__(self, bag):
        path = Path(bag)
        if not path.exists():
            raise BagError(f'{path}: no such bag')
        if path.is_dir():
            meta = path / METADATA_FILE
            files = sorted(path.glob('*.mcap'))
            if not files:
                raise BagError(f'{path}: no .mcap file in the bag directory')
            if not meta.is_file():
                raise BagError(f'{path}: incomplete bag (no {METADATA_FILE}); '
                               f'run `hfuzzy-nav bag repair {path}`')
            try:
                info = yaml.safe_load(meta.read_text())['rosbag2_bagfile_information']
                files = [path / p for p in info['relative_file_paths']]
            except (yaml.YAMLError, KeyError, TypeError):
                raise BagError(f'{meta}: not a rosbag2 metadata file') from None
        else:
            files = [path]
        self.path, self.files = path, files
        self.topics = {}      # name -> (msgtype, qos string)
        self._summaries = []
        for f in files:
            summary = _summary(f)
            self._summaries.append((f, summary))
            for ch in summary.channels.values():
                schema = summary.schemas.get(ch.schema_id)
                self.topics[ch.topic] = (schema.name if schema else '',
                                         ch.metadata.get('offered_qos_profiles', ''))

    def messages(self, topics=None):
        """BagMessages in log-time order, optionally only `topics`."""
        for f, summary in self._summaries:
            try:
                with open(f, 'rb') as fh:
                    reader = make_reader(fh)
                    for schema, channel, message in reader.iter_messages(topics=topics,
                                                                         log_time_order=True):
                        yield BagMessage(channel.topic, schema.name if schema else '',
                                         message.log_time, message.data, message.publish_time)
            except (McapError, ValueError, EOFError, OSError) as exc:
                raise BagError(f'{f}: corrupt MCAP data ({exc})') from None

    def counts(self):
        out = {}
        for _, summary in self._summaries:
            stats = summary.statistics
            for cid, n in (stats.channel_message_counts if stats else {}).items():
                topic = summary.channels[cid].topic
                out[topic] = out.get(topic, 0) + n
        return out


def _summary(path):
    try:
        with open(path, 'rb') as fh:
            reader = make_reader(fh)
            summary = reader.get_summary()
    except (McapError, ValueError, EOFError, OSError) as exc:
        raise BagError(f'{path}: not a readable MCAP file ({exc}); '
                       f'if it was cut short, run `hfuzzy-nav bag repair`') from None
    if summary is None:
        raise BagError(f'{path}: MCAP file without a summary (cut short?); '
                       f'run `hfuzzy-nav bag repair`')
    return summary


def decode(message):
    """The message as a rosbags object (attribute access like the ROS message)."""
    return typestore().deserialize_cdr(message.data, message.msgtype)


def salvage(path):
    """Schemas, channels and messages readable from the start of an MCAP file,
    stopping quietly at the first damaged or missing record."""
    schemas, channels, messages = {}, {}, []

    def take(record):
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            channels[record.id] = record
        elif isinstance(record, Message):
            messages.append(record)

    try:
        with open(path, 'rb') as fh:
            for record in StreamReader(fh, skip_magic=False, emit_chunks=False).records:
                take(record)
    except (McapError, ValueError, EOFError, OSError, KeyError, IndexError, AssertionError,
            Exception):  # noqa: BLE001 - a cut file fails in many ways; what was read stays
        pass
    return schemas, channels, messages


def repair(bag):
    """Rewrite a bag from what its MCAP file still holds; returns (path, counts)."""
    path = Path(bag)
    if not path.exists():
        raise BagError(f'{path}: no such bag')
    bag_dir = path if path.is_dir() else path.parent
    files = sorted(bag_dir.glob('*.mcap')) if path.is_dir() else [path]
    files = [f for f in files if not f.name.endswith('.damaged.mcap')]
    if not files:
        raise BagError(f'{bag_dir}: no .mcap file to repair')
    src = files[0]
    schemas, channels, messages = salvage(src)
    if not channels:
        raise BagError(f'{src}: no MCAP channels could be read: nothing to repair')
    damaged = src.with_name(src.stem + '.damaged.mcap')
    src.replace(damaged)
    out = BagFile(src)
    with open(src, 'wb') as fh:
        writer = McapWriter(fh, chunk_size=1024 * 1024)
        writer.start(profile='ros2', library='hfuzzy_nav repair')
        schema_ids = {sid: writer.register_schema(s.name, s.encoding, s.data)
                      for sid, s in schemas.items()}
        topic_of = {}
        for cid, ch in channels.items():
            new_id = writer.register_channel(ch.topic, ch.message_encoding,
                                             schema_ids.get(ch.schema_id, 0), ch.metadata)
            name = schemas[ch.schema_id].name if ch.schema_id in schemas else ''
            info = TopicInfo(ch.topic, name, ch.metadata.get('offered_qos_profiles', ''),
                             ch.metadata.get('topic_type_hash', ''), channel_id=new_id)
            out.topics[ch.topic] = info
            topic_of[cid] = info
        for m in sorted(messages, key=lambda m: m.log_time):
            info = topic_of.get(m.channel_id)
            if info is None:
                continue
            writer.add_message(info.channel_id, log_time=m.log_time, data=m.data,
                               publish_time=m.publish_time, sequence=m.sequence)
            out.seen(info, m.log_time)
        writer.finish()
    write_metadata(bag_dir, [out])
    damaged.unlink()
    return bag_dir, {t.name: t.count for t in out.topics.values()}


def print_info(bag):
    """`hfuzzy-nav bag info`: topics, types and message counts."""
    reader = BagReader(bag)
    counts = reader.counts()
    print(f'{bag}: {sum(counts.values())} messages')
    for topic, (msgtype, _) in sorted(reader.topics.items()):
        print(f'  {topic:<32} {counts.get(topic, 0):8d}  {msgtype}')


def print_repair(bag):
    """`hfuzzy-nav bag repair`: rewrite a damaged bag, print what it kept."""
    path, counts = repair(bag)
    print(f'repaired {path}: {sum(counts.values())} messages')
    for topic, n in sorted(counts.items()):
        print(f'  {topic:<32} {n:8d}')
