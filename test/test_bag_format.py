"""Bags as rosbag2 Jazzy writes them (messages serialised by rclpy), read back
by two independent readers."""
import yaml
from geometry_msgs.msg import Twist
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from rosbags.rosbag2 import Reader

from hfuzzy_nav.bags.bag import BagReader, BagWriter, decode, typestore

TWIST = 'geometry_msgs/msg/Twist'
ODOM = 'nav_msgs/msg/Odometry'


def write_bag(path, n=250):
    w = BagWriter(path)
    qos = [{'depth': 10, 'reliability': 'reliable', 'durability': 'transient_local'}]
    cmd = w.add_topic('/cmd_vel', TWIST, qos)
    odom = w.add_topic('/odom', ODOM)
    for k in range(n):
        t = 1_000_000_000 + k * 10_000_000
        msg = Twist()
        msg.linear.x, msg.angular.z = k * 0.01, -float(k)
        w.write(cmd, t, serialize_message(msg))
        if k % 2 == 0:
            o = Odometry()
            o.header.stamp.sec, o.child_frame_id = k, 'base_link'
            w.write(odom, t + 1, serialize_message(o))
    w.close()
    return n


def test_layout_metadata_and_channel_metadata(tmp_path):
    bag = tmp_path / 'run1'
    write_bag(bag)
    assert sorted(p.name for p in bag.iterdir()) == ['metadata.yaml', 'run1_0.mcap']
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    assert info['relative_file_paths'] == ['run1_0.mcap'] and info['message_count'] == 375
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert topics['/cmd_vel']['message_count'] == 250
    meta = topics['/cmd_vel']['topic_metadata']
    assert meta['type_description_hash'].startswith('RIHS01_')
    qos = meta['offered_qos_profiles']
    assert qos[0]['durability'] == 'transient_local' and qos[0]['history'] == 'keep_last'
    with open(bag / 'run1_0.mcap', 'rb') as fh:
        reader = make_reader(fh)
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
    schemas = {s.name: s for s in summary.schemas.values()}
    assert schemas[ODOM].encoding == 'ros2msg' and b'MSG: std_msgs/Header' in schemas[ODOM].data
    for ch in summary.channels.values():
        assert ch.message_encoding == 'cdr'
        assert set(ch.metadata) == {'offered_qos_profiles', 'topic_type_hash'}


def test_rosbags_reader_finds_every_message(tmp_path):
    bag = tmp_path / 'b'
    write_bag(bag)
    ts = typestore()
    with Reader(bag) as reader:
        conns = {c.topic: c for c in reader.connections}
        assert conns['/cmd_vel'].msgtype == TWIST and conns['/odom'].msgtype == ODOM
        got = [(c.topic, t, ts.deserialize_cdr(raw, c.msgtype)) for c, t, raw in reader.messages()]
    cmds = [(t, m) for topic, t, m in got if topic == '/cmd_vel']
    assert len(cmds) == 250 and len(got) == 375
    assert [t for t, _ in cmds] == [1_000_000_000 + k * 10_000_000 for k in range(250)]
    assert cmds[7][1].linear.x == 0.07 and cmds[7][1].angular.z == -7.0


def test_mcap_ros2_decoder_finds_every_message(tmp_path):
    bag = tmp_path / 'b'
    write_bag(bag)
    with open(bag / 'b_0.mcap', 'rb') as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        got = list(reader.iter_decoded_messages())
    odoms = [(m.log_time, d) for s, c, m, d in got if c.topic == '/odom']
    assert len(got) == 375 and len(odoms) == 125
    assert odoms[3][0] == 1_000_000_000 + 6 * 10_000_000 + 1
    assert odoms[3][1].header.stamp.sec == 6 and odoms[3][1].child_frame_id == 'base_link'


def test_own_reader_round_trips(tmp_path):
    bag = tmp_path / 'b'
    write_bag(bag)
    r = BagReader(bag)
    assert r.counts() == {'/cmd_vel': 250, '/odom': 125}
    msgs = list(r.messages(['/cmd_vel']))
    assert decode(msgs[-1]).linear.x == 2.49
