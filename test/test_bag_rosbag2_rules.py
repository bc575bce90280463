"""Bags checked against rosbag2 Jazzy's own rules for reading them.

rosbag2 is not installable here, so its decoder is transcribed below from its
source (github.com/ros2/rosbag2, branch jazzy), field by field and version by
version, over yaml-cpp's node semantics (yaml-cpp 0.8.0, which Jazzy's
yaml_cpp_vendor builds). The transcription is strict where rosbag2 is: a field
a version requires that is missing, a node of the wrong YAML kind, a number
that does not convert, all raise `Refused` where rosbag2 throws (and
`ros2 bag info/play` stop). Policy words rosbag2 does not know it reads as
*_UNKNOWN without throwing; `ros2 bag play` then fails creating the publisher
(rmw_fastrtps refuses unknown policies), which `check_playable` transcribes.

Then: bags this package writes (BagWriter, a repaired bag) pass, the MCAP
`rosbag2` record decodes under the same rules and agrees with metadata.yaml,
the old string form at version 9 is refused (so these tests can fail), and
bags in the old forms still read with BagReader.
"""
import re

import pytest
import yaml
from geometry_msgs.msg import Twist
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import Metadata
from mcap.writer import Writer as McapWriter
from nav_msgs.msg import Odometry, Path as PathMsg
from rclpy.serialization import serialize_message

from hfuzzy_nav.bags.bag import (BagReader, BagWriter, DEFAULT_QOS, INFINITE_DURATION, qos_yaml,
                                  repair, typestore)

TWIST = 'geometry_msgs/msg/Twist'
ODOM = 'nav_msgs/msg/Odometry'
PATH = 'nav_msgs/msg/Path'


class _NoAliases(yaml.SafeDumper):
    def ignore_aliases(self, data):
        return True


def dump(data):
    """YAML without aliases (rosbag2 never writes any; this package's reader refuses them)."""
    return yaml.dump(data, Dumper=_NoAliases, sort_keys=False)


class Refused(Exception):
    """Where rosbag2 (yaml-cpp) throws: the bag is refused."""


# --- yaml-cpp's node model ---------------------------------------------------
# A yaml-cpp Node is Null, Scalar (untyped text), Sequence or Map; a lookup of
# a missing key gives an invalid ("zombie") node. Built from PyYAML's composed
# nodes, which keep scalars as text, as yaml-cpp does.

class Node:
    def __init__(self, kind, value=None, key=None):
        self.kind, self.value, self.key = kind, value, key   # kind: zombie null scalar seq map

    def defined(self):                       # Node::IsDefined
        return self.kind != 'zombie'

    def __getitem__(self, key):              # const Node::operator[]: no insertion
        if self.kind == 'map':
            for k, v in self.value:
                if k.kind == 'scalar' and k.value == key:
                    return v
        return Node('zombie', key=key)

    def __iter__(self):                      # begin()..end(): nothing for null and scalars
        if self.kind == 'seq':
            return iter(self.value)
        if self.kind == 'map':
            return iter(self.value)
        return iter(())


def _node(n):
    if isinstance(n, yaml.ScalarNode):
        # yaml-cpp's SingleDocParser::HandleNode: a plain scalar without a tag
        # that IsNullString ('', ~, null, Null, NULL; src/null.cpp) is Null.
        if n.style is None and n.value in ('', '~', 'null', 'Null', 'NULL'):
            return Node('null')
        return Node('scalar', n.value)
    if isinstance(n, yaml.SequenceNode):
        return Node('seq', [_node(v) for v in n.value])
    return Node('map', [(_node(k), _node(v)) for k, v in n.value])


def load(text):
    """YAML::Load: an empty document is a Null node."""
    composed = yaml.compose(text, Loader=yaml.SafeLoader)
    return Node('null') if composed is None else _node(composed)


def _valid(node, what):
    """Node::as<T>() on an invalid node throws InvalidNode (node/impl.h)."""
    if not node.defined():
        raise Refused(f'InvalidNode: {what}: no key {node.key!r}')


def as_string(node, what):
    """as_if<std::string, void> (node/impl.h): Null reads as "null", a Scalar as
    its text, anything else throws TypedBadConversion<std::string>."""
    _valid(node, what)
    if node.kind == 'null':
        return 'null'
    if node.kind != 'scalar':
        raise Refused(f'TypedBadConversion<std::string>: {what} is a {node.kind}')
    return node.value


_INT = re.compile(r'([+-]?)(0[xX][0-9a-fA-F]+|0[0-7]*|[1-9][0-9]*)\s*$')


def as_int(node, what, bits, signed):
    """YAML_DEFINE_CONVERT_STREAMABLE (node/convert.h): a Scalar read by an
    iostream with the base taken from the text (0x hex, 0 octal), no leading
    space, only trailing space left over; '-' refused for unsigned types; out of
    range fails."""
    _valid(node, what)
    kind = f'{"" if signed else "u"}int{bits}_t'
    if node.kind != 'scalar':
        raise Refused(f'TypedBadConversion<{kind}>: {what} is a {node.kind}')
    text = node.value
    m = _INT.match(text)
    if m is None or (not signed and text.startswith('-')):
        raise Refused(f'TypedBadConversion<{kind}>: {what} = {text!r}')
    digits = m.group(2)
    base = 16 if digits[:2] in ('0x', '0X') else 8 if len(digits) > 1 and digits[0] == '0' else 10
    value = int(digits, base) * (-1 if m.group(1) == '-' else 1)
    lo, hi = (-(2 ** (bits - 1)), 2 ** (bits - 1) - 1) if signed else (0, 2 ** bits - 1)
    if not lo <= value <= hi:
        raise Refused(f'TypedBadConversion<{kind}>: {what} = {text!r} out of range')
    return value


def as_bool(node, what):
    """convert<bool>::decode (src/convert.cpp): y/n, yes/no, true/false, on/off
    in lower case, Capitalised or UPPER case."""
    _valid(node, what)
    if node.kind == 'scalar':
        s = node.value
        flexible = s == s.lower() or (s[:1].isupper() and (s[1:] == s[1:].lower() or s[1:] == s[1:].upper()))
        if flexible:
            for t, f in (('y', 'n'), ('yes', 'no'), ('true', 'false'), ('on', 'off')):
                if s.lower() == t:
                    return True
                if s.lower() == f:
                    return False
    raise Refused(f'TypedBadConversion<bool>: {what}')


def decode_for_version(node, what):
    """YAML::decode_for_version (rosbag2_storage/include/rosbag2_storage/qos.hpp):
    an undefined node throws TypedBadConversion<T>."""
    if not node.defined():
        raise Refused(f'TypedBadConversion: {what}: no key {node.key!r}')


# --- rmw's QoS names (rmw/include/rmw/types.h, rmw/src/qos_string_conversions.c, jazzy)

HISTORY = ['system_default', 'keep_last', 'keep_all', 'unknown']               # 0..3
RELIABILITY = ['system_default', 'reliable', 'best_effort', 'unknown', 'best_available']
DURABILITY = ['system_default', 'transient_local', 'volatile', 'unknown', 'best_available']
LIVELINESS = ['system_default', 'automatic', 'manual_by_node', 'manual_by_topic', 'unknown',
              'best_available']
INFINITE = (9223372036, 854775807)                                # RMW_DURATION_INFINITE
FOXY_INFINITE = [(0x7FFFFFFFFFFFFFFF // 10 ** 9, 0x7FFFFFFFFFFFFFFF % 10 ** 9),
                 (0x7FFFFFFF, 0xFFFFFFFF), (0x7FFFFFFF, 0x7FFFFFFF)]


def policy_from_str(table, word):
    """rmw_qos_*_policy_from_str: an exact match (strncmp including the NUL),
    anything else *_UNKNOWN; rmw has no word for MANUAL_BY_NODE."""
    return word if word in table and word != 'manual_by_node' else 'unknown'


def policy_from_int(table, value):
    """static_cast<rmw_qos_*_policy_t>(int): no range check in rosbag2."""
    return table[value] if 0 <= value < len(table) else f'<invalid {value}>'


# --- rosbag2_storage/src/rosbag2_storage/qos.cpp ----------------------------

def decode_rmw_time(node, what):
    """convert<rmw_time_t>::decode: sec and nsec as uint64_t; Foxy's "infinite"
    values become RMW_DURATION_INFINITE."""
    _valid(node, what)
    t = (as_int(node['sec'], f'{what}.sec', 64, False), as_int(node['nsec'], f'{what}.nsec', 64, False))
    return {'sec': INFINITE[0], 'nsec': INFINITE[1]} if t in FOXY_INFINITE else {'sec': t[0], 'nsec': t[1]}


def decode_qos(node, what):
    """convert<rclcpp::QoS>::decode, into Rosbag2QoS() (depth 10 until read).
    The form is detected per profile, whatever the bag's version: `history` an
    int in SYSTEM_DEFAULT..UNKNOWN means integer policies (version 8), otherwise
    words (version 9). `depth` is read only for keep_last."""
    q = {'depth': 10}
    hist = node['history']
    _valid(hist, f'{what}.history')       # convert<int>::decode calls Type() on it
    try:
        h = as_int(hist, f'{what}.history', 32, True)
        ints = 0 <= h <= 3
    except Refused:
        ints = False
    tables = {'reliability': RELIABILITY, 'durability': DURABILITY, 'liveliness': LIVELINESS}
    if ints:
        q['history'] = HISTORY[h]
        for key, table in tables.items():    # node[key].as<int>(), then static_cast
            q[key] = policy_from_int(table, as_int(node[key], f'{what}.{key}', 32, True))
    else:
        # convert<rmw_qos_*_policy_t>::decode: node.as<std::string>() then *_from_str
        q['history'] = policy_from_str(HISTORY, as_string(hist, f'{what}.history'))
        for key, table in tables.items():
            q[key] = policy_from_str(table, as_string(node[key], f'{what}.{key}'))
    q['form'] = 'ints' if ints else 'words'
    if q['history'] == 'keep_last':
        q['depth'] = as_int(node['depth'], f'{what}.depth', 32, True)
    for key in ('deadline', 'lifespan', 'liveliness_lease_duration'):
        q[key] = decode_rmw_time(node[key], f'{what}.{key}')
    q['avoid_ros_namespace_conventions'] = as_bool(node['avoid_ros_namespace_conventions'],
                                                   f'{what}.avoid_ros_namespace_conventions')
    return q


def decode_qos_vector(node, what):
    """convert<std::vector<rclcpp::QoS>>::decode (through decode_for_version):
    must be a Sequence, or it is a TypedBadConversion."""
    decode_for_version(node, what)
    if node.kind != 'seq':
        raise Refused(f'TypedBadConversion<std::vector<rclcpp::QoS>>: {what} is a {node.kind}')
    return [decode_qos(v, f'{what}[{i}]') for i, v in enumerate(node)]


def to_rclcpp_qos_vector(text, what):
    """rosbag2_storage::to_rclcpp_qos_vector: '' is none, otherwise YAML::Load and
    the vector decode above."""
    if text == '':
        return []
    return decode_qos_vector(load(text), what)


# --- rosbag2_storage/include/rosbag2_storage/yaml.hpp -----------------------

def decode_topic_metadata(node, version, what):
    """convert<rosbag2_storage::TopicMetadata>::decode."""
    t = {'name': as_string(node['name'], f'{what}.name'),
         'type': as_string(node['type'], f'{what}.type'),
         'serialization_format': as_string(node['serialization_format'], f'{what}.serialization_format'),
         'offered_qos_profiles': []}
    qos = node['offered_qos_profiles']
    if version >= 9:
        t['offered_qos_profiles'] = decode_qos_vector(qos, f'{what}.offered_qos_profiles')
    elif version >= 4:
        text = as_string(qos, f'{what}.offered_qos_profiles')
        t['offered_qos_profiles'] = to_rclcpp_qos_vector(text, f'{what}.offered_qos_profiles')
    t['type_description_hash'] = (as_string(node['type_description_hash'], f'{what}.type_description_hash')
                                  if version >= 7 else '')
    return t


def decode_topic_information(node, version, what):
    """convert<rosbag2_storage::TopicInformation>::decode."""
    decode_for_version(node['topic_metadata'], f'{what}.topic_metadata')
    return {'topic_metadata': decode_topic_metadata(node['topic_metadata'], version,
                                                    f'{what}.topic_metadata'),
            'message_count': as_int(node['message_count'], f'{what}.message_count', 64, False)}


def decode_nanoseconds(node, what):
    """convert<std::chrono::nanoseconds>::decode."""
    _valid(node, what)
    return {'nanoseconds': as_int(node['nanoseconds'], f'{what}.nanoseconds', 64, False)}


def decode_time_point(node, what):
    """convert<std::chrono::time_point<high_resolution_clock>>::decode."""
    _valid(node, what)
    return {'nanoseconds_since_epoch': as_int(node['nanoseconds_since_epoch'],
                                              f'{what}.nanoseconds_since_epoch', 64, False)}


def decode_file_information(node, what):
    """convert<rosbag2_storage::FileInformation>::decode."""
    _valid(node, what)
    return {'path': as_string(node['path'], f'{what}.path'),
            'starting_time': decode_time_point(node['starting_time'], f'{what}.starting_time'),
            'duration': decode_nanoseconds(node['duration'], f'{what}.duration'),
            'message_count': as_int(node['message_count'], f'{what}.message_count', 64, False)}


def decode_sequence(node, what, element):
    """convert<std::vector<T>>::decode (node/convert.h) through Node::as."""
    _valid(node, what)
    if node.kind != 'seq':
        raise Refused(f'TypedBadConversion<std::vector>: {what} is a {node.kind}')
    return [element(v, f'{what}[{i}]') for i, v in enumerate(node)]


def decode_custom_data(node, what):
    """convert<std::unordered_map<std::string, std::string>>::decode: iterates
    the node (Null and Scalars give nothing; a Sequence's items have no key and
    throw), each key and value as<std::string>."""
    _valid(node, what)
    out = {}
    if node.kind == 'seq':
        for _ in node:
            raise Refused(f'InvalidNode: {what} is a sequence')
    elif node.kind == 'map':
        for k, v in node:
            out.setdefault(as_string(k, f'{what} key'), as_string(v, f'{what} value'))
    return out


def decode_bag_metadata(node):
    """convert<rosbag2_storage::BagMetadata>::decode: which fields each version
    requires, and how each is read."""
    m = {'version': as_int(node['version'], 'version', 32, True)}
    v = m['version']
    m['storage_identifier'] = as_string(node['storage_identifier'], 'storage_identifier')
    m['duration'] = decode_nanoseconds(node['duration'], 'duration')
    m['starting_time'] = decode_time_point(node['starting_time'], 'starting_time')
    m['message_count'] = as_int(node['message_count'], 'message_count', 64, False)
    topics = node['topics_with_message_count']
    decode_for_version(topics, 'topics_with_message_count')
    if topics.kind != 'seq':
        raise Refused('TypedBadConversion<std::vector<TopicInformation>>: '
                      f'topics_with_message_count is a {topics.kind}')
    m['topics_with_message_count'] = [decode_topic_information(t, v, f'topics_with_message_count[{i}]')
                                      for i, t in enumerate(topics)]
    m['relative_file_paths'] = decode_sequence(node['relative_file_paths'], 'relative_file_paths',
                                               as_string)
    if v >= 3:   # "fields introduced by rosbag2_compression"
        m['compression_format'] = as_string(node['compression_format'], 'compression_format')
        m['compression_mode'] = as_string(node['compression_mode'], 'compression_mode')
    if v >= 5:
        m['files'] = decode_sequence(node['files'], 'files', decode_file_information)
    if v >= 6:
        m['custom_data'] = decode_custom_data(node['custom_data'], 'custom_data')
    if v >= 8:
        m['ros_distro'] = as_string(node['ros_distro'], 'ros_distro')
    return m


def read_metadata_yaml(bag):
    """MetadataIo::read_metadata (rosbag2_storage/src/rosbag2_storage/metadata_io.cpp):
    YAML::LoadFile, then ["rosbag2_bagfile_information"].as<BagMetadata>()."""
    try:
        root = load((bag / 'metadata.yaml').read_text())
    except yaml.YAMLError as exc:
        raise Refused(f'ParserException: {exc}') from None
    info = root['rosbag2_bagfile_information']
    _valid(info, 'metadata.yaml')
    return decode_bag_metadata(info)


def read_mcap_plugin_metadata(mcap_path):
    """MCAPStorage::read_metadata (rosbag2_storage_mcap/src/mcap_storage.cpp): the
    `rosbag2` records found through the summary's metadata index
    (McapReader::metadataIndexes, ReadRecord at its offset), each
    `serialized_metadata` decoded with convert<BagMetadata>::decode (the last
    wins); a record without it (or with it empty) sets version 8; with no record
    the version stays BagMetadata's default, 9 (bag_metadata.hpp). Either way the
    channels' QoS decode detects the form per profile. Then per channel (each must
    have its schema):
    the type from the schema, QoS from the channel's `offered_qos_profiles`
    string (to_rclcpp_qos_vector), `topic_type_hash`; counts from Statistics."""
    with open(mcap_path, 'rb') as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        header = reader.get_header()
        assert summary is not None and summary.statistics is not None, 'no summary/statistics'
        meta = {'version': 9}
        records = []
        for index in summary.metadata_indexes:
            if index.name != 'rosbag2':
                continue
            fh.seek(index.offset)
            opcode = fh.read(9)[0]                             # opcode, record length
            assert opcode == Opcode.METADATA, f'no metadata record at {index.offset}'
            records.append(Metadata.read(ReadDataStream(fh)))
        for rec in records:
            text = rec.metadata.get('serialized_metadata', '')
            if text:
                meta = decode_bag_metadata(load(text))
            else:
                meta['version'] = 8
        stats = summary.statistics
        topics = []
        for cid, ch in summary.channels.items():
            if ch.schema_id not in summary.schemas:
                raise Refused(f'Could not find schema for topic {ch.topic}')
            qos = ch.metadata.get('offered_qos_profiles')
            topics.append({'name': ch.topic, 'type': summary.schemas[ch.schema_id].name,
                           'serialization_format': ch.message_encoding,
                           'offered_qos_profiles': [] if qos is None else
                           to_rclcpp_qos_vector(qos, f'channel {ch.topic}'),
                           'type_description_hash': ch.metadata.get('topic_type_hash', ''),
                           'message_count': stats.channel_message_counts.get(cid, 0)})
        return {'header': header, 'records': records, 'metadata': meta, 'topics': topics,
                'schemas': list(summary.schemas.values()),
                'message_count': stats.message_count,
                'starting_time': stats.message_start_time,
                'duration': stats.message_end_time - stats.message_start_time}


# What `ros2 bag play` then does with the QoS: publisher_qos_for_topic
# (rosbag2_transport/src/rosbag2_transport/player.cpp) takes the recorded offer
# (Rosbag2QoS::adapt_offer_to_recorded_offers, history replaced by keep_last);
# rmw_fastrtps' fill_entity_qos_from_profile
# (rmw_fastrtps_shared_cpp/src/qos.cpp) refuses any other reliability,
# durability or liveliness value ("Unknown QoS ... policy"); best_available is
# resolved before it (rmw_dds_common, rmw_fastrtps_cpp/src/rmw_publisher.cpp).
PLAYABLE = {'reliability': {'system_default', 'reliable', 'best_effort', 'best_available'},
            'durability': {'system_default', 'transient_local', 'volatile', 'best_available'},
            'liveliness': {'system_default', 'automatic', 'manual_by_topic', 'best_available'}}


def check_playable(meta):
    for t in meta['topics_with_message_count']:
        for q in t['topic_metadata']['offered_qos_profiles']:
            for key, ok in PLAYABLE.items():
                if q[key] not in ok:
                    raise Refused(f'{t["topic_metadata"]["name"]}: Unknown QoS {key} policy ({q[key]})')


def encode_qos(q):
    """convert<rclcpp::QoS>::encode at version 9: what rosbag2 writes for a decoded profile."""
    return {'history': q['history'], 'depth': q['depth'], 'reliability': q['reliability'],
            'durability': q['durability'], 'deadline': q['deadline'], 'lifespan': q['lifespan'],
            'liveliness': q['liveliness'], 'liveliness_lease_duration': q['liveliness_lease_duration'],
            'avoid_ros_namespace_conventions': q['avoid_ros_namespace_conventions']}


# --- the bags ----------------------------------------------------------------

QOS = {
    '/cmd_vel': [{'history': 'keep_last', 'depth': 10, 'reliability': 'reliable', 'durability': 'volatile'}],
    '/reference_path': [{'history': 'keep_last', 'depth': 1, 'reliability': 'reliable',
                         'durability': 'transient_local'}],
    '/odom': [{'history': 'keep_last', 'depth': 5, 'reliability': 'best_effort',
               'durability': 'volatile', 'deadline': {'sec': 0, 'nsec': 200_000_000}},
              # a second publisher as the graph reports it (history unknown, depth 0)
              {'history': 'unknown', 'depth': 0, 'reliability': 'reliable', 'durability': 'volatile'}],
}
TYPES = {'/cmd_vel': TWIST, '/reference_path': PATH, '/odom': ODOM}


def write_bag(bag, n=300):
    w = BagWriter(bag)
    topics = {name: w.add_topic(name, TYPES[name], QOS[name]) for name in QOS}
    w.write(topics['/reference_path'], 1_000_000_000, serialize_message(PathMsg()))
    for k in range(n):
        t = 1_000_000_000 + k * 10_000_000
        msg = Twist()
        msg.linear.x = k * 0.01
        w.write(topics['/cmd_vel'], t, serialize_message(msg))
        if k % 3 == 0:
            w.write(topics['/odom'], t + 1, serialize_message(Odometry()))
        if k % 100 == 99:
            w.flush()
    w.close()
    return {'/cmd_vel': n, '/odom': (n + 2) // 3, '/reference_path': 1}


def expected_profile(p):
    return dict(DEFAULT_QOS, **p)


def check_bag(bag, counts):
    """The bag as `ros2 bag info/play` of Jazzy reads it: metadata.yaml, then the
    MCAP file through the storage plugin; both agree with what was written."""
    meta = read_metadata_yaml(bag)
    check_playable(meta)
    assert meta['version'] == 9 and meta['storage_identifier'] == 'mcap'
    assert meta['ros_distro'] == 'jazzy' and meta['custom_data'] == {}
    assert meta['compression_format'] == '' and meta['compression_mode'] == ''
    mcap = bag / meta['relative_file_paths'][0]
    assert meta['relative_file_paths'] == [mcap.name] and mcap.is_file()
    assert [f['path'] for f in meta['files']] == [mcap.name]
    topics = {t['topic_metadata']['name']: t for t in meta['topics_with_message_count']}
    assert {k: t['message_count'] for k, t in topics.items()} == counts
    assert meta['message_count'] == sum(counts.values()) == meta['files'][0]['message_count']
    ts = typestore()
    for name, t in topics.items():
        tm = t['topic_metadata']
        assert tm['type'] == TYPES[name] and tm['serialization_format'] == 'cdr'
        assert tm['type_description_hash'] == ts.hash_rihs01(TYPES[name])
        got = tm['offered_qos_profiles']
        assert all(q['form'] == 'words' for q in got)          # version 9: words, as rosbag2 encodes
        assert len(got) == len(QOS[name])
        for q, p in zip(got, QOS[name]):
            want = expected_profile(p)
            if q['history'] != 'keep_last':     # rosbag2 reads depth only for keep_last
                want['depth'] = 10
            assert encode_qos(q) == want

    # The file is what rosbag2 would write again after reading it: the same
    # fields in the same order, QoS policies as words, durations {sec, nsec}.
    raw = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert list(raw) == ['version', 'storage_identifier', 'duration', 'starting_time', 'message_count',
                         'topics_with_message_count', 'compression_format', 'compression_mode',
                         'relative_file_paths', 'files', 'custom_data', 'ros_distro']
    for t in raw['topics_with_message_count']:
        assert list(t) == ['topic_metadata', 'message_count']
        assert list(t['topic_metadata']) == ['name', 'type', 'serialization_format',
                                             'offered_qos_profiles', 'type_description_hash']
        for q in t['topic_metadata']['offered_qos_profiles']:
            assert list(q) == list(DEFAULT_QOS)
    assert all(list(f) == ['path', 'starting_time', 'duration', 'message_count'] for f in raw['files'])
    assert raw['custom_data'] is None   # yaml-cpp writes an empty map as ~

    plugin = read_mcap_plugin_metadata(mcap)
    assert plugin['header'].profile == 'ros2'
    assert all(s.encoding == 'ros2msg' for s in plugin['schemas'])
    assert len(plugin['records']) == 1 and set(plugin['records'][0].metadata) == {'serialized_metadata'}
    record = plugin['metadata']
    check_playable(record)
    assert record == meta                       # the record is the bag's metadata, as rosbag2 writes it
    assert yaml.safe_load(plugin['records'][0].metadata['serialized_metadata']) == raw
    # Channels: QoS as one string (serialize_rclcpp_qos_vector), the type hash, the counts.
    by_name = {t['name']: t for t in plugin['topics']}
    assert {k: t['message_count'] for k, t in by_name.items()} == counts
    assert plugin['message_count'] == meta['message_count']
    assert plugin['starting_time'] == meta['starting_time']['nanoseconds_since_epoch']
    assert plugin['duration'] == meta['duration']['nanoseconds']
    for name, t in by_name.items():
        tm = topics[name]['topic_metadata']
        assert t['type'] == tm['type'] and t['type_description_hash'] == tm['type_description_hash']
        assert t['offered_qos_profiles'] == tm['offered_qos_profiles']
    return meta


def test_a_written_bag_passes_rosbag2_jazzys_rules(tmp_path):
    bag = tmp_path / 'run'
    counts = write_bag(bag)
    meta = check_bag(bag, counts)
    odom = next(t for t in meta['topics_with_message_count'] if t['topic_metadata']['name'] == '/odom')
    first, second = odom['topic_metadata']['offered_qos_profiles']
    assert first['reliability'] == 'best_effort' and first['deadline'] == {'sec': 0, 'nsec': 200_000_000}
    assert second['history'] == 'unknown'
    latched = next(t for t in meta['topics_with_message_count']
                   if t['topic_metadata']['name'] == '/reference_path')
    assert latched['topic_metadata']['offered_qos_profiles'][0]['durability'] == 'transient_local'


def test_a_repaired_bag_passes_too(tmp_path):
    bag = tmp_path / 'cut'
    write_bag(bag, 3000)
    mcap = bag / 'cut_0.mcap'
    with open(mcap, 'r+b') as fh:
        fh.truncate(int(mcap.stat().st_size * 0.7))   # as a recorder killed with SIGKILL leaves it
    (bag / 'metadata.yaml').unlink()
    _, counts, _ = repair(bag)
    assert counts['/reference_path'] == 1 and 1000 < counts['/cmd_vel'] < 3000
    check_bag(bag, counts)


def test_a_bag_without_messages_passes(tmp_path):
    bag = tmp_path / 'empty'
    w = BagWriter(bag)
    w.add_topic('/cmd_vel', TWIST, QOS['/cmd_vel'])
    w.close()
    meta = read_metadata_yaml(bag)
    assert meta['message_count'] == 0 and meta['topics_with_message_count'][0]['message_count'] == 0
    assert read_mcap_plugin_metadata(bag / 'empty_0.mcap')['metadata'] == meta


def old_string_form(bag, version):
    """Rewrite a bag's metadata.yaml with offered_qos_profiles as one string:
    this package's earlier version-9 bags, or (with integers) rosbag2's version 8."""
    path = bag / 'metadata.yaml'
    doc = yaml.safe_load(path.read_text())
    info = doc['rosbag2_bagfile_information']
    info['version'] = version
    for t in info['topics_with_message_count']:
        profiles = t['topic_metadata']['offered_qos_profiles']
        if isinstance(profiles, str):
            profiles = yaml.safe_load(profiles)
        if version == 8:
            profiles = [dict(p, history=HISTORY.index(p['history']),
                             reliability=RELIABILITY.index(p['reliability']),
                             durability=DURABILITY.index(p['durability']),
                             liveliness=LIVELINESS.index(p['liveliness'])) for p in profiles]
        t['topic_metadata']['offered_qos_profiles'] = dump(profiles)
    path.write_text(dump(doc))


def test_the_old_string_form_is_refused_at_version_9(tmp_path):
    bag = tmp_path / 'old'
    write_bag(bag, 30)
    read_metadata_yaml(bag)
    old_string_form(bag, 9)
    with pytest.raises(Refused, match=r'TypedBadConversion<std::vector<rclcpp::QoS>>.*'
                                      r'offered_qos_profiles is a scalar'):
        read_metadata_yaml(bag)
    old_string_form(bag, 8)   # the string form is right at version 8
    meta = read_metadata_yaml(bag)
    assert meta['version'] == 8
    assert all(q['form'] == 'ints' for t in meta['topics_with_message_count']
               for q in t['topic_metadata']['offered_qos_profiles'])


def rules_text(**changes):
    """A small version-9 metadata.yaml, with fields changed or removed (None)."""
    q = dict(DEFAULT_QOS)
    topic = {'name': '/a', 'type': TWIST, 'serialization_format': 'cdr',
             'offered_qos_profiles': [q], 'type_description_hash': 'RIHS01_x'}
    info = {'version': 9, 'storage_identifier': 'mcap', 'duration': {'nanoseconds': 1},
            'starting_time': {'nanoseconds_since_epoch': 2}, 'message_count': 1,
            'topics_with_message_count': [{'topic_metadata': topic, 'message_count': 1}],
            'compression_format': '', 'compression_mode': '', 'relative_file_paths': ['a_0.mcap'],
            'files': [{'path': 'a_0.mcap', 'starting_time': {'nanoseconds_since_epoch': 2},
                       'duration': {'nanoseconds': 1}, 'message_count': 1}],
            'custom_data': None, 'ros_distro': 'jazzy'}
    version = changes.get('version', 9)
    if isinstance(version, int) and version < 9 and 'topic_offered_qos_profiles' not in changes:
        topic['offered_qos_profiles'] = dump([q])    # versions 4-8: one string
    for key, value in changes.items():
        where, name = (q, key[4:]) if key.startswith('qos_') else (topic, key[6:]) \
            if key.startswith('topic_') else (info, key)
        if value is None:
            del where[name]
        else:
            where[name] = value
    return dump({'rosbag2_bagfile_information': info})


def decode_text(text):
    return decode_bag_metadata(load(text)['rosbag2_bagfile_information'])


@pytest.mark.parametrize('changes, match', [
    ({'ros_distro': None}, 'InvalidNode: ros_distro'),
    ({'ros_distro': None, 'version': 8}, 'InvalidNode: ros_distro'),
    ({'files': None}, 'InvalidNode: files'),
    ({'custom_data': None, 'version': 6}, 'InvalidNode: custom_data'),
    ({'compression_mode': None, 'version': 3}, 'InvalidNode: compression_mode'),
    ({'relative_file_paths': None}, 'InvalidNode: relative_file_paths'),
    ({'topics_with_message_count': {}}, r'TopicInformation.*is a map'),
    ({'storage_identifier': ['mcap']}, r'TypedBadConversion<std::string>: storage_identifier'),
    ({'starting_time': {'nanoseconds_since_epoch': -5}}, 'TypedBadConversion<uint64_t>'),
    ({'files': 'a_0.mcap'}, r'std::vector.*files is a scalar'),
    ({'topic_type_description_hash': None}, 'type_description_hash'),
    ({'topic_offered_qos_profiles': None}, 'TypedBadConversion: .*offered_qos_profiles'),
    ({'topic_offered_qos_profiles': qos_yaml([{}])}, 'offered_qos_profiles is a scalar'),
    ({'topic_offered_qos_profiles': [DEFAULT_QOS], 'version': 8}, r'std::string.*is a seq'),
    ({'topic_name': None}, r'InvalidNode: .*topic_metadata.name'),
    ({'topic_type_description_hash': None, 'version': 7}, 'type_description_hash'),
    ({'qos_deadline': None}, r'InvalidNode: .*deadline'),
    ({'qos_deadline': {'sec': -1, 'nsec': 0}}, r'TypedBadConversion<uint64_t>.*deadline.sec'),
    ({'qos_avoid_ros_namespace_conventions': 'maybe'}, 'TypedBadConversion<bool>'),
    ({'qos_depth': None}, r'InvalidNode: .*depth'),
    ({'qos_history': None}, r'InvalidNode: .*history'),
    ({'message_count': 1.5}, r'TypedBadConversion<uint64_t>: message_count'),
    ({'version': 'nine'}, r'TypedBadConversion<int32_t>: version'),
    ({'duration': {'seconds': 1}}, r'InvalidNode: duration.nanoseconds'),
    ({'custom_data': ['x']}, 'InvalidNode: custom_data'),
])
def test_the_transcribed_rules_refuse_what_rosbag2_refuses(changes, match):
    with pytest.raises(Refused, match=match):
        decode_text(rules_text(**changes))


def test_the_transcribed_rules_accept_what_rosbag2_accepts():
    assert decode_text(rules_text())['version'] == 9
    # depth is read only for keep_last; old versions lack the later fields
    decode_text(rules_text(qos_history='keep_all', qos_depth=None))
    decode_text(rules_text(version=7, ros_distro=None))        # ros_distro from version 8
    decode_text(rules_text(version=6, ros_distro=None, topic_type_description_hash=None,
                           topic_offered_qos_profiles=''))   # '' is no profiles
    decode_text(rules_text(version=2, compression_format=None, compression_mode=None, files=None,
                           custom_data=None, ros_distro=None, topic_type_description_hash=None,
                           topic_offered_qos_profiles=None))
    meta = decode_text(rules_text(version=5, custom_data=None, ros_distro=None,
                                  topic_type_description_hash=None,
                                  topic_offered_qos_profiles=qos_yaml([{}])))
    assert meta['topics_with_message_count'][0]['topic_metadata']['type_description_hash'] == ''
    # integer policies inside the sequence are detected per profile, as rosbag2 does
    meta = decode_text(rules_text(qos_history=1, qos_reliability=2, qos_durability=1, qos_liveliness=1))
    q = meta['topics_with_message_count'][0]['topic_metadata']['offered_qos_profiles'][0]
    assert (q['form'], q['reliability'], q['durability']) == ('ints', 'best_effort', 'transient_local')
    # Foxy's infinite durations read as RMW_DURATION_INFINITE
    q = decode_text(rules_text(qos_lifespan={'sec': 0x7FFFFFFF, 'nsec': 0xFFFFFFFF})
                    )['topics_with_message_count'][0]['topic_metadata']['offered_qos_profiles'][0]
    assert q['lifespan'] == INFINITE_DURATION


def test_an_unknown_policy_word_reads_as_unknown_and_does_not_play():
    meta = decode_text(rules_text(qos_reliability='reliabel'))
    assert meta['topics_with_message_count'][0]['topic_metadata']['offered_qos_profiles'][0][
        'reliability'] == 'unknown'
    with pytest.raises(Refused, match='Unknown QoS reliability policy'):
        check_playable(meta)
    # case matters to rmw (strncmp)
    with pytest.raises(Refused, match='Unknown QoS durability policy'):
        check_playable(decode_text(rules_text(qos_durability='VOLATILE')))


def test_rosbags_reads_the_bag_with_its_qos(tmp_path):
    from rosbags.rosbag2 import Reader
    bag = tmp_path / 'run'
    counts = write_bag(bag, 60)
    with Reader(bag) as reader:
        assert reader.message_count == sum(counts.values())
        conns = {c.topic: c for c in reader.connections}
        assert {t: c.msgcount for t, c in conns.items()} == counts
        odom = conns['/odom'].ext.offered_qos_profiles
        latched = conns['/reference_path'].ext.offered_qos_profiles
        assert [q.reliability.name for q in odom] == ['BEST_EFFORT', 'RELIABLE']
        assert odom[0].depth == 5 and odom[0].deadline.sec == 0 and odom[0].deadline.nsec == 200_000_000
        assert latched[0].durability.name == 'TRANSIENT_LOCAL'
        assert len(list(reader.messages())) == sum(counts.values())


# --- bags in the old forms still read ----------------------------------------

def write_rosbag2_v8_bag(bag, channel_qos=True):
    """A bag as rosbag2 before Jazzy wrote it, by hand: metadata.yaml at version 8
    with offered_qos_profiles one string of integer policies, the MCAP channels
    holding the same string, no `rosbag2` record."""
    bag.mkdir()
    ts = typestore()
    profiles = [{'history': 1, 'depth': 1, 'reliability': 1, 'durability': 1,
                 'deadline': {'sec': 0x7FFFFFFF, 'nsec': 0xFFFFFFFF},
                 'lifespan': {'sec': 0x7FFFFFFF, 'nsec': 0xFFFFFFFF}, 'liveliness': 1,
                 'liveliness_lease_duration': {'sec': 0x7FFFFFFF, 'nsec': 0xFFFFFFFF},
                 'avoid_ros_namespace_conventions': False},
                {'history': 3, 'depth': 0, 'reliability': 2, 'durability': 2,
                 'deadline': {'sec': 0, 'nsec': 0}, 'lifespan': {'sec': 0, 'nsec': 0},
                 'liveliness': 1, 'liveliness_lease_duration': {'sec': 0, 'nsec': 0},
                 'avoid_ros_namespace_conventions': False}]
    qos_text = dump(profiles)
    name = f'{bag.name}_0.mcap'
    with open(bag / name, 'wb') as fh:
        w = McapWriter(fh)
        w.start(profile='ros2', library='rosbag2 (by hand)')
        sid = w.register_schema(TWIST, 'ros2msg', ts.generate_msgdef(TWIST, ros_version=2)[0].encode())
        meta = {'offered_qos_profiles': qos_text} if channel_qos else {}
        cid = w.register_channel('/cmd_vel', 'cdr', sid, meta)
        for k in range(5):
            msg = Twist()
            msg.linear.x = float(k)
            w.add_message(cid, log_time=10 + k, publish_time=10 + k, data=serialize_message(msg))
        w.finish()
    info = {'version': 8, 'storage_identifier': 'mcap', 'duration': {'nanoseconds': 4},
            'starting_time': {'nanoseconds_since_epoch': 10}, 'message_count': 5,
            'topics_with_message_count': [{'topic_metadata': {
                'name': '/cmd_vel', 'type': TWIST, 'serialization_format': 'cdr',
                'offered_qos_profiles': qos_text, 'type_description_hash': ts.hash_rihs01(TWIST)},
                'message_count': 5}],
            'compression_format': '', 'compression_mode': '', 'relative_file_paths': [name],
            'files': [{'path': name, 'starting_time': {'nanoseconds_since_epoch': 10},
                       'duration': {'nanoseconds': 4}, 'message_count': 5}],
            'custom_data': None, 'ros_distro': 'iron'}
    (bag / 'metadata.yaml').write_text(dump({'rosbag2_bagfile_information': info}))


@pytest.mark.parametrize('channel_qos', [True, False])
def test_a_version_8_bag_reads_with_its_qos(tmp_path, channel_qos):
    bag = tmp_path / 'v8'
    write_rosbag2_v8_bag(bag, channel_qos)
    assert read_metadata_yaml(bag)['version'] == 8      # rosbag2 reads it too
    plugin = read_mcap_plugin_metadata(bag / 'v8_0.mcap')   # what `ros2 bag info v8_0.mcap` reads
    assert plugin['records'] == [] and plugin['topics'][0]['message_count'] == 5
    if channel_qos:
        assert plugin['topics'][0]['offered_qos_profiles'][0]['form'] == 'ints'
    r = BagReader(bag)
    assert r.counts() == {'/cmd_vel': 5}
    first, second = r.qos['/cmd_vel']
    assert (first['history'], first['depth'], first['reliability'], first['durability']) == \
        ('keep_last', 1, 'reliable', 'transient_local')
    assert first['deadline'] == INFINITE_DURATION                  # Foxy's infinite, as rosbag2 reads it
    assert (second['history'], second['reliability']) == ('unknown', 'best_effort')
    profiles = yaml.safe_load(r.topics['/cmd_vel'][1])              # what the player reads
    assert len(profiles) == 2


def test_this_packages_older_version_9_string_bags_read_with_their_qos(tmp_path):
    bag = tmp_path / 'older'
    counts = write_bag(bag, 30)
    old_string_form(bag, 9)
    r = BagReader(bag)
    assert r.counts() == counts
    assert [q['reliability'] for q in r.qos['/odom']] == ['best_effort', 'reliable']
    assert r.qos['/reference_path'][0]['durability'] == 'transient_local'
    # and `repair` rewrites it in rosbag2 Jazzy's form
    (bag / 'metadata.yaml').unlink()
    _, repaired, _ = repair(bag)
    assert repaired == counts
    check_bag(bag, counts)


def test_qos_comes_from_metadata_yaml_when_a_channel_lacks_it(tmp_path):
    bag = tmp_path / 'v8'
    write_rosbag2_v8_bag(bag, channel_qos=False)
    r = BagReader(bag)
    assert r.qos['/cmd_vel'][0]['durability'] == 'transient_local'
    # the same with the sequence form
    doc = yaml.safe_load((bag / 'metadata.yaml').read_text())
    tm = doc['rosbag2_bagfile_information']['topics_with_message_count'][0]['topic_metadata']
    tm['offered_qos_profiles'] = [dict(DEFAULT_QOS, reliability='best_effort')]
    doc['rosbag2_bagfile_information']['version'] = 9
    (bag / 'metadata.yaml').write_text(dump(doc))
    assert BagReader(bag).qos['/cmd_vel'][0]['reliability'] == 'best_effort'
