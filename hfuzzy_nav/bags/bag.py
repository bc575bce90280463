"""rosbag2 bags in MCAP, without rosbag2: writing (crash-safe: small chunks,
flushed often), reading (every chunk's CRC checked, damaged chunks skipped:
bag_scan.py), and repairing a bag left without its footer or its
metadata.yaml, or with damaged chunks. No rclpy in here; messages stay CDR bytes until decoded with
rosbags' typestore.

The bag is laid out as rosbag2 Jazzy lays it out (branch jazzy of ros2/rosbag2):
metadata.yaml at version 9 with each topic's offered_qos_profiles a YAML
sequence of QoS maps (rosbag2_storage/include/rosbag2_storage/yaml.hpp,
rosbag2_storage/src/rosbag2_storage/qos.cpp); in the MCAP file (profile ros2,
schemas ros2msg) the channel metadata offered_qos_profiles is that sequence as
one string, and a metadata record `rosbag2` holds the same bag metadata under
`serialized_metadata` (rosbag2_storage_mcap/src/mcap_storage.cpp), written at
close and by `repair`. Bags in the older string form still read."""
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from mcap._chunk_builder import ChunkBuilder
from mcap.writer import Writer as McapWriter

from hfuzzy_nav.core.config import MAX_FILE_BYTES, parse_yaml
from hfuzzy_nav.core.errors import HfuzzyError
from hfuzzy_nav.bags.bag_scan import scan

METADATA_FILE = 'metadata.yaml'
BAG_VERSION = 9
ROS_DISTRO = 'jazzy'
INFINITE_DURATION = {'sec': 9223372036, 'nsec': 854775807}   # RMW_DURATION_INFINITE
DEFAULT_QOS = {'history': 'keep_last', 'depth': 10, 'reliability': 'reliable',
               'durability': 'volatile', 'deadline': INFINITE_DURATION,
               'lifespan': INFINITE_DURATION, 'liveliness': 'automatic',
               'liveliness_lease_duration': INFINITE_DURATION,
               'avoid_ros_namespace_conventions': False}
# rmw's policy enums by value (rmw/include/rmw/types.h, jazzy), named as
# rmw/src/qos_string_conversions.c names them; rosbag2 writes 'unknown' for the
# *_UNKNOWN values (rosbag2_storage/src/rosbag2_storage/qos.cpp). None: a value
# without a name (the deprecated MANUAL_BY_NODE).
QOS_POLICIES = {
    'history': ('system_default', 'keep_last', 'keep_all', 'unknown'),
    'reliability': ('system_default', 'reliable', 'best_effort', 'unknown', 'best_available'),
    'durability': ('system_default', 'transient_local', 'volatile', 'unknown', 'best_available'),
    'liveliness': ('system_default', 'automatic', None, 'manual_by_topic', 'unknown',
                   'best_available'),
}
QOS_DURATIONS = ('deadline', 'lifespan', 'liveliness_lease_duration')
# Foxy's RMW "infinite" values, which rosbag2 reads as RMW_DURATION_INFINITE (qos.cpp).
_FOXY_INFINITE = ({'sec': 0x7FFFFFFF, 'nsec': 0xFFFFFFFF}, {'sec': 0x7FFFFFFF, 'nsec': 0x7FFFFFFF})
_UINT64 = 2 ** 64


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


class _Rosbag2Dumper(yaml.SafeDumper):
    """Block YAML laid out as yaml-cpp lays out rosbag2's: sequences indented
    under their key, empty strings as "", null as ~, no aliases."""

    def ignore_aliases(self, data):
        return True

    def increase_indent(self, flow=False, indentless=False):
        return super().increase_indent(flow, False)


_Rosbag2Dumper.add_representer(str, lambda dumper, s: dumper.represent_scalar(
    'tag:yaml.org,2002:str', s, style='"' if s == '' else None))
_Rosbag2Dumper.add_representer(type(None), lambda dumper, _: dumper.represent_scalar(
    'tag:yaml.org,2002:null', '~'))


def _dump(data):
    return yaml.dump(data, Dumper=_Rosbag2Dumper, sort_keys=False, default_flow_style=False,
                     allow_unicode=True, width=1 << 30)


def _policy(key, value, strict):
    names = QOS_POLICIES[key]
    if isinstance(value, int) and not isinstance(value, bool):   # the version-8 form
        if 0 <= value < len(names) and names[value] is not None:
            return names[value]
        if strict:
            raise BagError(f'QoS {key}: no such policy value {value}')
        return 'unknown'
    if isinstance(value, str) and value in names:
        return value
    if strict:
        raise BagError(f'QoS {key}: {value!r} is not one of {", ".join(n for n in names if n)}')
    return 'unknown'   # what rmw_qos_*_policy_from_str gives rosbag2 for any other word


def _duration(key, value):
    if not (isinstance(value, dict) and all(
            isinstance(value.get(k), int) and not isinstance(value.get(k), bool)
            and 0 <= value[k] < _UINT64 for k in ('sec', 'nsec'))):
        raise BagError(f'QoS {key}: expected {{sec, nsec}} as non-negative integers, got {value!r}')
    value = {'sec': value['sec'], 'nsec': value['nsec']}
    return dict(INFINITE_DURATION) if value in _FOXY_INFINITE else value


def qos_profile(profile, strict=True):
    """One QoS profile as rosbag2 Jazzy writes it at version 9 (its keys in its
    order, policies as words, durations as {sec, nsec}), missing keys from
    DEFAULT_QOS. Integer policies (the version-8 form) become words. With
    `strict` (writing), unknown keys and policy words are a BagError; without
    (reading), unknown words read as 'unknown' as rosbag2 reads them."""
    if not isinstance(profile, dict):
        raise BagError(f'a QoS profile must be a mapping, got {type(profile).__name__}')
    extra = sorted(str(k) for k in profile if k not in DEFAULT_QOS)
    if extra and strict:
        raise BagError(f'QoS profile: unknown key {extra[0]!r}')
    p = dict(DEFAULT_QOS, **{k: v for k, v in profile.items() if k in DEFAULT_QOS})
    depth = p['depth']
    if not isinstance(depth, int) or isinstance(depth, bool) or not 0 <= depth < _UINT64:
        raise BagError(f'QoS depth: expected a non-negative integer, got {depth!r}')
    if not isinstance(p['avoid_ros_namespace_conventions'], bool):
        raise BagError('QoS avoid_ros_namespace_conventions: expected true or false')
    out = {}
    for key in DEFAULT_QOS:
        if key in QOS_POLICIES:
            out[key] = _policy(key, p[key], strict)
        elif key in QOS_DURATIONS:
            out[key] = _duration(key, p[key])
        else:
            out[key] = p[key]
    return out


def qos_profiles(value, strict=False):
    """The profiles of an offered_qos_profiles value in any form rosbag2 has
    written: a YAML sequence (metadata.yaml version 9), or one string holding
    that sequence (MCAP channel metadata; metadata.yaml versions 4-8, with
    integer policies, and this package's older version-9 bags). '' is none."""
    if isinstance(value, str):
        if not value.strip():
            return []
        try:
            value = parse_yaml(value)
        except yaml.YAMLError:
            raise BagError('offered_qos_profiles: not YAML') from None
    if not isinstance(value, list):
        raise BagError(f'offered_qos_profiles: expected a sequence, got {type(value).__name__}')
    return [qos_profile(p, strict) for p in value]


def qos_yaml(profiles):
    """The offered_qos_profiles string rosbag2 Jazzy writes in MCAP channel
    metadata (serialize_rclcpp_qos_vector at version 9: policies as words)."""
    return _dump(qos_profiles(list(profiles), strict=True))


def _readable_qos(value):
    """The profiles of a value read from a bag, [] when they are unreadable."""
    try:
        return qos_profiles(value)
    except BagError:
        return []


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


class _SelfDescribingChunks(ChunkBuilder):
    """Every chunk starts with the schemas and channels known so far (MCAP
    allows identical repeats), so each chunk reads alone: a damaged chunk
    cannot orphan the messages of the intact chunks after it."""

    def __init__(self):
        super().__init__()
        self.known = []

    def add_schema(self, schema):
        self.known.append(schema)
        super().add_schema(schema)

    def add_channel(self, channel):
        self.known.append(channel)
        super().add_channel(channel)

    def reset(self):
        super().reset()
        for record in self.known:
            record.write(self.record_writer)


def mcap_writer(stream, chunk_size, library):
    """An MCAP writer (profile ros2) whose chunks are self-describing."""
    writer = McapWriter(stream, chunk_size=chunk_size)
    # The library keeps its chunk builder private; a changed name fails loudly here.
    if not isinstance(getattr(writer, '_Writer__chunk_builder', None), ChunkBuilder):
        raise RuntimeError('mcap.writer.Writer changed: cannot make chunks self-describing')
    writer._Writer__chunk_builder = _SelfDescribingChunks()
    writer.start(profile='ros2', library=library)
    return writer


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
        self.writer = mcap_writer(self.stream, chunk_size, 'hfuzzy_nav')
        self.schemas = {}
        self.custom_data = {}    # str -> str, into metadata.yaml (e.g. provenance)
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
        info = TopicInfo(name, msgtype, qos_yaml(qos_profiles or [{}]),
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
        """Finish the MCAP file (with rosbag2's `rosbag2` metadata record) and
        write metadata.yaml."""
        if self.closed:
            return
        self.closed = True
        info = bag_metadata([self.file], self.custom_data)
        try:
            add_rosbag2_record(self.writer, info)
            self.writer.finish()
        finally:
            try:
                self.stream.close()
            except OSError:
                pass     # the error that matters is the one raised above
        _write_metadata_file(self.dir, info)


def bag_metadata(files, custom_data=None):
    """The bag's metadata, every field rosbag2 Jazzy writes at version 9, in its
    order (YAML::convert<rosbag2_storage::BagMetadata>::encode in
    rosbag2_storage/include/rosbag2_storage/yaml.hpp)."""
    start = min((f.start_ns for f in files if f.start_ns is not None), default=0)
    end = max((f.end_ns for f in files if f.end_ns is not None), default=0)
    topics = {}
    for f in files:
        for t in f.topics.values():
            entry = topics.setdefault(t.name, {'topic_metadata': {
                'name': t.name, 'type': t.msgtype, 'serialization_format': 'cdr',
                'offered_qos_profiles': _readable_qos(t.qos_profiles),
                'type_description_hash': t.type_hash or ''},
                'message_count': 0})
            entry['message_count'] += t.count
    return {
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
        'custom_data': dict(custom_data) if custom_data else None,   # yaml-cpp writes {} as ~
        'ros_distro': ROS_DISTRO,
    }


def serialized_metadata(info):
    """The text rosbag2's MCAP plugin stores as `serialized_metadata` (YAML::Dump
    of the encoded BagMetadata: no `rosbag2_bagfile_information` key above it)."""
    return _dump(info).rstrip('\n')


def add_rosbag2_record(writer, info):
    """The MCAP metadata record rosbag2's MCAP plugin writes (MCAPStorage::update_metadata
    in rosbag2_storage_mcap/src/mcap_storage.cpp). Reading a bare .mcap file, the
    plugin finds it through the summary's metadata index (MCAPStorage::read_metadata)
    for the version, compression, files, custom_data and ros_distro; a bag cut
    short has no summary, so this is written at close (and by `repair`)."""
    writer.add_metadata('rosbag2', {'serialized_metadata': serialized_metadata(info)})


def _write_metadata_file(bag_dir, info):
    path = Path(bag_dir) / METADATA_FILE
    tmp = path.with_name(METADATA_FILE + '.tmp')
    try:
        tmp.write_text(_dump({'rosbag2_bagfile_information': info}))
    except OSError:
        tmp.unlink(missing_ok=True)
        raise
    tmp.replace(path)


@dataclass
class BagMessage:
    topic: str
    msgtype: str
    log_time_ns: int
    data: bytes
    publish_time_ns: int = 0


class BagReader:
    """A complete bag (metadata.yaml and MCAP files with their footers), read
    with every chunk's CRC checked. A damaged chunk is reported (`damaged`,
    and a warning through `warn`) and skipped, or refused with `strict`.

    `topics` maps a topic to (type, offered_qos_profiles string) as the MCAP
    channel holds it, or, for a channel without it, as metadata.yaml does (a
    sequence at version 9, a string before; converted to the string form);
    `qos` maps a topic to those profiles as dicts in rosbag2 Jazzy's form."""

    def __init__(self, bag, strict=False, warn=None):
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
            names, meta_qos, custom = _read_metadata(meta)
            files = [path / p for p in names]
        else:
            files, meta_qos, custom = [path], {}, {}
        self.path, self.files = path, files
        self.custom_data = custom   # metadata.yaml's custom_data (str -> str)
        self.topics = {}      # name -> (msgtype, qos string)
        self.qos = {}         # name -> [QoS profile dicts]
        self.damaged = []     # (file, offset, reason)
        self._messages = []   # BagMessage, in log-time order
        for f in files:
            found = _scan_file(f)
            for offset, note in found.notes:
                if warn:
                    warn(f'{f}: at byte {offset}: {note}')
            for offset, reason in found.damaged:
                self.damaged.append((f, offset, reason))
                if strict:
                    raise BagError(f'{f}: damaged at byte {offset}: {reason} (--strict)')
                if warn:
                    warn(f'{f}: damaged at byte {offset}: {reason}; skipped')
            names = {}
            for cid, ch in found.channels.items():
                schema = found.schemas.get(ch.schema_id)
                names[cid] = (ch.topic, schema.name if schema else '')
                qos_text = ch.metadata.get('offered_qos_profiles', '')
                if not qos_text and ch.topic in meta_qos:
                    qos_text = meta_qos[ch.topic]
                if ch.topic not in self.topics:
                    self.topics[ch.topic] = (names[cid][1], qos_text)
                    self.qos[ch.topic] = _readable_qos(qos_text)
            for m in found.messages:
                if m.channel_id in names:
                    topic, msgtype = names[m.channel_id]
                    self._messages.append(BagMessage(topic, msgtype, m.log_time, m.data,
                                                     m.publish_time))
        self._messages.sort(key=lambda m: m.log_time_ns)   # stable: file order within a time

    def messages(self, topics=None):
        """BagMessages in log-time order, optionally only `topics`."""
        wanted = set(topics) if topics else None
        return (m for m in self._messages if wanted is None or m.topic in wanted)

    def provenance(self):
        """What the run was made of (core/provenance.py): metadata.yaml's
        custom_data, else the message on its topic (a repaired bag); {} if none."""
        from hfuzzy_nav.core import provenance
        if any(k.startswith('hfuzzy_nav.') for k in self.custom_data):
            return dict(self.custom_data)
        for m in self.messages([provenance.TOPIC]):
            try:
                return provenance.parse(decode(m).data)
            except (BagError, ValueError):
                return {}
        return {}

    def counts(self):
        out = {}
        for m in self._messages:
            out[m.topic] = out.get(m.topic, 0) + 1
        return out


def _read_metadata(meta):
    """The bag's MCAP file names (plain names of regular files in the bag
    directory) and {topic: offered_qos_profiles string} of the topics whose QoS
    metadata.yaml holds readably, in either form."""
    try:
        if meta.stat().st_size > MAX_FILE_BYTES:
            raise BagError(f'{meta}: larger than {MAX_FILE_BYTES} bytes: not a rosbag2 metadata file')
        info = parse_yaml(meta.read_bytes().decode('utf-8'))['rosbag2_bagfile_information']
        files = info['relative_file_paths']
        if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
            raise TypeError
    except (yaml.YAMLError, KeyError, TypeError, UnicodeDecodeError, OSError):
        raise BagError(f'{meta}: not a rosbag2 metadata file') from None
    for name in files:
        path = meta.parent / name
        if Path(name).name != name or name in ('.', '..') or not path.is_file():
            raise BagError(f'{meta}: relative_file_paths names {name!r}, not a file of the bag')
    custom = info.get('custom_data')
    custom = {str(k): str(v) for k, v in custom.items()} if isinstance(custom, dict) else {}
    return files, _metadata_qos(info), custom


def _metadata_qos(info):
    out = {}
    topics = info.get('topics_with_message_count') if isinstance(info, dict) else None
    for entry in topics if isinstance(topics, list) else ():
        meta = entry.get('topic_metadata') if isinstance(entry, dict) else None
        if not isinstance(meta, dict) or not isinstance(meta.get('name'), str):
            continue
        try:
            out.setdefault(meta['name'], qos_yaml(qos_profiles(meta.get('offered_qos_profiles', ''))))
        except BagError:
            continue
    return out


def _scan_file(path):
    """The scan of one complete MCAP file, or a one-line BagError."""
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise BagError(f'{path}: cannot be read: {exc.strerror}') from None
    found = scan(data)
    if not found.readable:
        raise BagError(f'{path}: not a readable MCAP file')
    if not found.has_footer:
        raise BagError(f'{path}: MCAP file cut short (no footer); run `hfuzzy-nav bag repair`')
    return found


def decode(message):
    """The message as a rosbags object (attribute access like the ROS message); a
    BagError for bytes that are intact (their CRC held) but not that message."""
    try:
        return typestore().deserialize_cdr(message.data, message.msgtype)
    except Exception as exc:  # noqa: BLE001 - rosbags raises several types for bad CDR
        raise BagError(f'{message.topic} at {message.log_time_ns * 1e-9:.3f} s: not a valid '
                       f'{message.msgtype} ({type(exc).__name__})') from None


def repair(bag, out=None, warn=lambda line: None):
    """Rewrite a bag from what its MCAP file still holds (every chunk whose CRC
    holds, those after a damaged one too); returns (bag directory written,
    counts, whether anything was written). Nothing is ever deleted or emptied:
    the new file is written beside under a temporary name and only then takes
    the MCAP's name, the original kept as <name>.damaged.mcap; with `out`
    (a directory, for a full or read-only filesystem) the repaired bag is
    written to out/<bag name>/ and the bag is left as it is. A bag that is whole
    already is left alone (so a second repair changes nothing). `warn` gets a
    line for each damaged part skipped."""
    path = Path(bag)
    if not path.exists():
        raise BagError(f'{path}: no such bag')
    bag_dir = path if path.is_dir() else path.parent
    files = sorted(bag_dir.glob('*.mcap')) if path.is_dir() else [path]
    files = [f for f in files if '.damaged' not in f.name]
    if not files:
        raise BagError(f'{bag_dir}: no .mcap file to repair')
    src = files[0]
    try:
        found = scan(src.read_bytes())
    except OSError as exc:
        raise BagError(f'{src}: cannot be read: {exc.strerror}') from None
    schemas, channels, messages = found.schemas, found.channels, found.messages
    if not channels:
        raise BagError(f'{src}: no MCAP channels could be read: nothing to repair')
    if out is None and path.is_dir() and found.has_footer and not found.damaged:
        try:
            BagReader(bag_dir)
            return bag_dir, BagReader(bag_dir).counts(), False    # whole: nothing to do
        except BagError:
            pass
    dest = Path(out) / bag_dir.name if out is not None else bag_dir
    if out is not None:
        if dest.exists() and any(dest.iterdir()):
            raise BagError(f'{dest}: already exists and is not empty')
        try:
            dest.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise BagError(f'{dest}: cannot be created: {exc.strerror}') from None
    final = dest / src.name
    partial = dest / (src.name + '.repairing')
    result = BagFile(final)
    notes = []
    swapped = False
    try:
        with open(partial, 'wb') as fh:
            writer = mcap_writer(fh, 1024 * 1024, 'hfuzzy_nav repair')
            info = _rewrite(writer, schemas, channels, messages, result, src, notes)
            writer.finish()
            fh.flush()
            os.fsync(fh.fileno())
        if out is None:
            src.replace(_free_name(src.with_name(src.stem + '.damaged.mcap')))
        partial.replace(final)
        swapped = True
        _write_metadata_file(dest, info)
    except OSError as exc:
        partial.unlink(missing_ok=True)   # only our own unfinished copy
        where = (f'{final.name} is repaired, metadata.yaml not written: repair again' if swapped
                 else 'the bag is as it was')
        raise BagError(f'{dest}: cannot write the repaired bag: {exc.strerror} ({where}); '
                       'give --out DIR on another filesystem') from None
    for offset, reason in found.damaged:
        warn(f'{src}: skipped at byte {offset}: {reason}')
    for note in notes:
        warn(note)
    return dest, {t.name: t.count for t in result.topics.values()}, True


def _free_name(path):
    """path, or path with .1, .2 ... before its suffixes when it exists."""
    candidate, k = path, 0
    while candidate.exists():
        k += 1
        candidate = path.with_name(path.name.replace('.damaged.mcap', f'.damaged.{k}.mcap'))
    return candidate


def _rewrite(writer, schemas, channels, messages, out, src, notes):
    """The scanned records into a new MCAP writer; returns the bag's metadata."""
    schema_ids = {sid: writer.register_schema(s.name, s.encoding, s.data)
                  for sid, s in schemas.items()}
    topic_of = {}
    for cid, ch in channels.items():
        # The channel metadata as rosbag2 Jazzy writes it: QoS as words (an
        # older bag's integers converted), and both keys present.
        try:
            qos = qos_profiles(ch.metadata.get('offered_qos_profiles', ''))
        except BagError as exc:
            qos = []
            notes.append(f'{src}: {ch.topic}: {exc}; written as none')
        metadata = dict(ch.metadata, offered_qos_profiles=qos_yaml(qos),
                        topic_type_hash=ch.metadata.get('topic_type_hash', ''))
        new_id = writer.register_channel(ch.topic, ch.message_encoding,
                                         schema_ids.get(ch.schema_id, 0), metadata)
        name = schemas[ch.schema_id].name if ch.schema_id in schemas else ''
        info = TopicInfo(ch.topic, name, metadata['offered_qos_profiles'],
                         metadata['topic_type_hash'], channel_id=new_id)
        out.topics[ch.topic] = info
        topic_of[cid] = info
    for m in sorted(messages, key=lambda m: m.log_time):
        info = topic_of.get(m.channel_id)
        if info is None:
            continue
        writer.add_message(info.channel_id, log_time=m.log_time, data=m.data,
                           publish_time=m.publish_time, sequence=m.sequence)
        out.seen(info, m.log_time)
    info = bag_metadata([out])
    add_rosbag2_record(writer, info)
    return info


def warn_stderr(line):
    """Where readers report the damaged parts they skip."""
    print(f'warning: {line}', file=sys.stderr)


def print_info(bag):
    """`hfuzzy-nav bag info`: topics, types and message counts."""
    reader = BagReader(bag, warn=warn_stderr)
    counts = reader.counts()
    print(f'{bag}: {sum(counts.values())} messages')
    for topic, (msgtype, _) in sorted(reader.topics.items()):
        print(f'  {topic:<32} {counts.get(topic, 0):8d}  {msgtype}')


def print_repair(bag, out=None):
    """`hfuzzy-nav bag repair`: rewrite a damaged bag, print what it kept."""
    path, counts, written = repair(bag, out, warn=print)
    if not written:
        print(f'{path}: whole already: nothing to repair')
        return
    kept = sorted(Path(bag).glob('*.damaged*.mcap')) if out is None and Path(bag).is_dir() else []
    print(f'repaired {path}: {sum(counts.values())} messages'
          + (f' (the original kept as {kept[-1].name})' if kept else ''))
    for topic, n in sorted(counts.items()):
        print(f'  {topic:<32} {n:8d}')
