"""tf2_msgs/TFMessage and nav2_msgs/action/FollowPath as scripts/build-interfaces
builds them (or as a full ROS install has them): Jazzy's definitions, Jazzy's
type hashes, and usable by rclpy across processes.

The hashes are checked against an independent implementation: rosbags'
RIHS01 (its Jazzy typestore for TFMessage; for the action, the upstream
FollowPath.action text plus the wrapper types rosidl derives from it). The
hashes of the built types are read from their C type support, the functions
rmw uses for `topic_type_hash`, and for the two topics that cross processes
here also from the graph, as a remote publisher reports them.
"""
import ctypes
import hashlib
import math
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy

from ros_harness import ROOT

UPSTREAM = Path(__file__).resolve().parent / 'data' / 'jazzy_interfaces'
VENDORED = ROOT / 'scripts' / 'interfaces'
# Git blob ids of the upstream files on the jazzy branches (ros2/geometry2 646342c6,
# the same in releases 0.36.0-0.36.4; ros-navigation/navigation2 f4108e5b, the same
# in 1.3.3-1.3.13): the fixtures must be those files byte for byte.
UPSTREAM_BLOBS = {
    'tf2_msgs/msg/TFMessage.msg': 'fda1e4d0985406667d26b7b36cbbedc9bb497074',
    'nav2_msgs/action/FollowPath.action': '80b0a1d4efcd5e50e240e0530764ad8ef4817fc6',
}

try:
    from nav2_msgs.action import FollowPath
    from tf2_msgs.msg import TFMessage
    MISSING = None
except ImportError as e:  # each test fails with this (not the whole collection)
    MISSING = f'{e}: run scripts/setup-venv (it builds tf2_msgs and nav2_msgs into .venv)'


@pytest.fixture(autouse=True)
def _interfaces_importable():
    if MISSING:
        pytest.fail(MISSING, pytrace=False)


def git_blob_id(data):
    return hashlib.sha1(b'blob %d\0' % len(data) + data).hexdigest()


def without_comments(text):
    """The definition's lines with comments and blank lines dropped (no string
    constants with '#' in these files)."""
    lines = (re.sub(r'#.*', '', line).rstrip() for line in text.splitlines())
    return [line for line in lines if line]


# --- the type hash the C type support reports -------------------------------------------

class _TypeHash(ctypes.Structure):
    _fields_ = [('version', ctypes.c_uint8), ('value', ctypes.c_uint8 * 32)]


_GET_HASH = ctypes.CFUNCTYPE(ctypes.POINTER(_TypeHash), ctypes.c_void_p)
_PTR = ctypes.sizeof(ctypes.c_void_p)
# Slot of get_type_hash_func in rosidl_runtime_c's (Jazzy) type support structs,
# counted in pointers: message {identifier, data, func, get_type_hash_func, ...};
# service {identifier, data, func, request, response, event, event_create,
# event_destroy, get_type_hash_func, ...}; action {goal_service, result_service,
# cancel_service, feedback_message, status_message, get_type_hash_func, ...}.
_HASH_SLOT = {'msg': 3, 'srv': 8, 'action': 5}


def _capsule_pointer(capsule):
    name = ctypes.pythonapi.PyCapsule_GetName
    name.restype, name.argtypes = ctypes.c_char_p, [ctypes.py_object]
    get = ctypes.pythonapi.PyCapsule_GetPointer
    get.restype, get.argtypes = ctypes.c_void_p, [ctypes.py_object, ctypes.c_char_p]
    return get(capsule, name(capsule))


def reported_hash(cls, kind='msg'):
    """RIHS01 string of a generated message/service/action class's type support."""
    cls.__class__.__import_type_support__()
    ts = _capsule_pointer(cls._TYPE_SUPPORT)
    fn = ctypes.cast(ts + _HASH_SLOT[kind] * _PTR, ctypes.POINTER(ctypes.c_void_p))[0]
    h = _GET_HASH(fn)(ts).contents
    return f'RIHS{h.version:02d}_{bytes(h.value).hex()}'


# --- the independent hashes: rosbags, from the upstream text ------------------------------

# The types rosidl derives from an action X (rosidl_parser.definition.Action and
# Service), written as .msg text; the service and action entries are the
# structures that rosidl's type description hashes for them.
_DERIVED = {
    'X_SendGoal_Request': 'unique_identifier_msgs/UUID goal_id\nX_Goal goal',
    'X_SendGoal_Response': 'bool accepted\nbuiltin_interfaces/Time stamp',
    'X_SendGoal_Event': ('service_msgs/ServiceEventInfo info\nX_SendGoal_Request[<=1] request\n'
                         'X_SendGoal_Response[<=1] response'),
    'X_GetResult_Request': 'unique_identifier_msgs/UUID goal_id',
    'X_GetResult_Response': 'int8 status\nX_Result result',
    'X_GetResult_Event': ('service_msgs/ServiceEventInfo info\nX_GetResult_Request[<=1] request\n'
                          'X_GetResult_Response[<=1] response'),
    'X_FeedbackMessage': 'unique_identifier_msgs/UUID goal_id\nX_Feedback feedback',
    'X_SendGoal': ('X_SendGoal_Request request_message\nX_SendGoal_Response response_message\n'
                   'X_SendGoal_Event event_message'),
    'X_GetResult': ('X_GetResult_Request request_message\nX_GetResult_Response response_message\n'
                    'X_GetResult_Event event_message'),
    'X': ('X_Goal goal\nX_Result result\nX_Feedback feedback\nX_SendGoal send_goal_service\n'
          'X_GetResult get_result_service\nX_FeedbackMessage feedback_message'),
}


def _char_as_uint8(desc):
    """A rosbags field description with .msg `char` read as rosidl reads it.

    rosidl's msg-to-IDL step turns a .msg `char` into `uint8`, and the type
    description hashes that; rosbags 0.11 hashes it as the IDL type `char`
    (type id 13). Only service_msgs/ServiceEventInfo (`char[16] client_gid`)
    of the types here has one; the test checks the result against its wheel.
    """
    from rosbags.typesys.base import Nodetype
    kind, rest = desc
    if kind == Nodetype.BASE and rest[0] == 'char':
        return kind, ('uint8', rest[1])
    if kind in (Nodetype.ARRAY, Nodetype.SEQUENCE):
        return kind, (_char_as_uint8(rest[0]), rest[1])
    return desc


@pytest.fixture(scope='module')
def jazzy():
    """rosbags' Jazzy typestore plus nav2_msgs/action/FollowPath* from the upstream text."""
    from rosbags.typesys import Stores, get_typestore, get_types_from_msg
    store = get_typestore(Stores.ROS2_JAZZY)  # a new store of its own: editing it is local
    for name, (consts, fields) in list(store.fielddefs.items()):
        fixed = [(fname, _char_as_uint8(desc)) for fname, desc in fields]
        if fixed != list(fields):
            store.fielddefs[name] = (consts, fixed)
    goal, result, feedback = (UPSTREAM / 'nav2_msgs/action/FollowPath.action').read_text().split('---')
    base = 'nav2_msgs/action/FollowPath'
    types = {}
    for suffix, text in (('_Goal', goal), ('_Result', result), ('_Feedback', feedback)):
        types.update(get_types_from_msg(text, base + suffix))
    for name, text in _DERIVED.items():
        types.update(get_types_from_msg(text.replace('X', 'FollowPath'),
                                        'nav2_msgs/action/' + name.replace('X', 'FollowPath')))
    store.register(types)
    return store


def test_fixtures_are_the_upstream_jazzy_files():
    for rel, blob in UPSTREAM_BLOBS.items():
        assert git_blob_id((UPSTREAM / rel).read_bytes()) == blob, rel


def test_vendored_definitions_are_jazzy_s_field_for_field():
    for rel in UPSTREAM_BLOBS:
        assert without_comments((VENDORED / rel).read_text()) == \
            without_comments((UPSTREAM / rel).read_text()), rel


def test_tfmessage_hash_is_jazzy_s(jazzy):
    assert reported_hash(TFMessage) == jazzy.hash_rihs01('tf2_msgs/msg/TFMessage')
    assert TFMessage.get_fields_and_field_types() == {
        'transforms': 'sequence<geometry_msgs/TransformStamped>'}


def test_followpath_hashes_are_jazzy_s(jazzy):
    impl = FollowPath.Impl
    classes = {
        'FollowPath_Goal': FollowPath.Goal,
        'FollowPath_Result': FollowPath.Result,
        'FollowPath_Feedback': FollowPath.Feedback,
        'FollowPath_FeedbackMessage': impl.FeedbackMessage,
        'FollowPath_SendGoal_Request': impl.SendGoalService.Request,
        'FollowPath_SendGoal_Response': impl.SendGoalService.Response,
        'FollowPath_SendGoal_Event': impl.SendGoalService.Event,
        'FollowPath_GetResult_Request': impl.GetResultService.Request,
        'FollowPath_GetResult_Response': impl.GetResultService.Response,
        'FollowPath_GetResult_Event': impl.GetResultService.Event,
    }
    got = {name: reported_hash(cls) for name, cls in classes.items()}
    got['FollowPath_SendGoal'] = reported_hash(impl.SendGoalService, 'srv')
    got['FollowPath_GetResult'] = reported_hash(impl.GetResultService, 'srv')
    got['FollowPath'] = reported_hash(FollowPath, 'action')
    want = {name: jazzy.hash_rihs01('nav2_msgs/action/' + name) for name in got}
    assert got == want
    # The one correction made to rosbags' store (see _char_as_uint8) agrees with the
    # service_msgs wheel's ServiceEventInfo (the class the generated Event messages use).
    ServiceEventInfo = type(impl.SendGoalService.Event().info)
    assert ServiceEventInfo.__module__.startswith('service_msgs.msg')
    assert reported_hash(ServiceEventInfo) == jazzy.hash_rihs01('service_msgs/msg/ServiceEventInfo')
    assert len(set(got.values())) == len(got)


def test_followpath_constants_are_jazzy_s(jazzy):
    consts, _ = jazzy.fielddefs['nav2_msgs/action/FollowPath_Result']
    assert len(consts) == 9
    for name, typ, value in consts:
        assert typ == 'uint16' and getattr(FollowPath.Result, name) == value, name
    assert FollowPath.Result.CONTROLLER_TIMED_OUT == 107


# --- across processes --------------------------------------------------------------------

TF_PUBLISHER = r'''
import sys, time
import rclpy
from geometry_msgs.msg import TransformStamped
from tf2_msgs.msg import TFMessage
rclpy.init()
node = rclpy.create_node('iface_test_tf_publisher')
pub = node.create_publisher(TFMessage, '/tf', 10)
t = TransformStamped()
t.header.frame_id, t.child_frame_id = 'odom', 'iface_test_base_link'
t.transform.translation.x, t.transform.rotation.z, t.transform.rotation.w = 1.5, 0.6, 0.8
end = time.monotonic() + float(sys.argv[1])  # ends by itself should nobody stop it
while time.monotonic() < end:
    t.header.stamp = node.get_clock().now().to_msg()
    pub.publish(TFMessage(transforms=[t]))
    rclpy.spin_once(node, timeout_sec=0.05)
'''

FOLLOW_PATH_SERVER = r'''
import math, sys, time
import rclpy
from rclpy.action import ActionServer
from nav2_msgs.action import FollowPath
rclpy.init()
node = rclpy.create_node('iface_test_follow_path_server')
FEEDBACK = '/iface_test/follow_path/_action/feedback'

def execute(goal_handle):
    poses = goal_handle.request.path.poses
    length = sum(math.dist((a.pose.position.x, a.pose.position.y), (b.pose.position.x, b.pose.position.y))
                 for a, b in zip(poses, poses[1:]))
    end = time.monotonic() + 10.0  # feedback only once the client's subscription has matched
    while node.count_subscribers(FEEDBACK) == 0 and time.monotonic() < end:
        time.sleep(0.02)
    for k in range(3):
        goal_handle.publish_feedback(FollowPath.Feedback(distance_to_goal=length * (1 - k / 2), speed=0.25))
        time.sleep(0.05)
    goal_handle.succeed()
    return FollowPath.Result(error_code=FollowPath.Result.NONE,
                             error_msg=f'{goal_handle.request.controller_id}: {len(poses)} poses')

server = ActionServer(node, FollowPath, '/iface_test/follow_path', execute)
end = time.monotonic() + float(sys.argv[1])  # ends by itself should nobody stop it
while time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.05)
'''


@pytest.fixture
def spawn():
    """Start `python -c CODE` children (in this run's DDS domain: conftest's
    isolate_dds is in os.environ); each is stopped by its PID at the end."""
    started = []

    def start(code, lifetime_s=40.0):
        p = subprocess.Popen([sys.executable, '-c', code, str(lifetime_s)], cwd=ROOT,
                             stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT)
        started.append(p)
        return p

    yield start
    for p in started:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
            try:
                p.wait(5)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(5)
        if p.stdout:
            p.stdout.close()


def alive(p):
    assert p.poll() is None, p.stdout.read().decode(errors='replace')


def test_tfmessage_crosses_processes(probe, spawn, jazzy):
    assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST' and os.environ['ROS_DOMAIN_ID']
    pub = spawn(TF_PUBLISHER)
    got = probe.subscribe(TFMessage, '/tf', QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))

    def ours():  # /tf may carry others' transforms too
        return [m for m in got if m.transforms and m.transforms[0].child_frame_id == 'iface_test_base_link']

    probe.spin_until(lambda: ours() or pub.poll() is not None, 20.0, 'a TFMessage from the publisher process')
    alive(pub)
    t = ours()[-1].transforms[0]
    assert len(ours()[-1].transforms) == 1 and t.header.frame_id == 'odom'
    assert (t.transform.translation.x, t.transform.rotation.z, t.transform.rotation.w) == (1.5, 0.6, 0.8)
    assert t.header.stamp.sec > 0
    # The remote publisher announces Jazzy's hash for its type. Its node name can
    # reach the graph cache after its data (it travels on ros_discovery_info).
    def info():
        return [i for i in probe.node.get_publishers_info_by_topic('/tf')
                if i.node_name == 'iface_test_tf_publisher']
    probe.spin_until(lambda: info(), 20.0, "the publisher's node name in the graph")
    info = info()
    assert len(info) == 1 and str(info[0].topic_type_hash) == jazzy.hash_rihs01('tf2_msgs/msg/TFMessage')


def test_followpath_goal_feedback_and_result_across_processes(probe, spawn, jazzy):
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path as PathMsg
    from rclpy.action import ActionClient
    server = spawn(FOLLOW_PATH_SERVER)
    client = ActionClient(probe.node, FollowPath, '/iface_test/follow_path')
    try:
        probe.spin_until(lambda: client.server_is_ready() or server.poll() is not None, 20.0,
                         'the FollowPath server process')
        alive(server)
        path = PathMsg()
        path.header.frame_id = 'odom'
        for x, y in ((0.0, 0.0), (3.0, 4.0)):
            p = PoseStamped()
            p.header.frame_id = 'odom'
            p.pose.position.x, p.pose.position.y, p.pose.orientation.w = x, y, 1.0
            path.poses.append(p)
        feedback = []
        sent = client.send_goal_async(FollowPath.Goal(path=path, controller_id='FollowPath'),
                                      feedback_callback=lambda m: feedback.append(m.feedback))
        probe.spin_until(sent.done, 10.0, 'the goal to be accepted')
        handle = sent.result()
        assert handle.accepted
        result = handle.get_result_async()
        probe.spin_until(result.done, 15.0, 'the result')
        outcome = result.result()
        assert outcome.status == 4  # action_msgs/GoalStatus STATUS_SUCCEEDED
        assert outcome.result.error_code == FollowPath.Result.NONE
        assert outcome.result.error_msg == 'FollowPath: 2 poses'
        probe.spin_for(0.2)  # feedback published just before the result may still be in flight
        assert feedback and math.isclose(feedback[0].distance_to_goal, 5.0, rel_tol=1e-6)
        assert feedback[-1].speed == 0.25
        def info():
            return probe.node.get_publishers_info_by_topic('/iface_test/follow_path/_action/feedback')
        probe.spin_until(lambda: [i.node_name for i in info()] == ['iface_test_follow_path_server'],
                         20.0, "the server's node name in the graph")
        info = info()
        assert str(info[0].topic_type_hash) == \
            jazzy.hash_rihs01('nav2_msgs/action/FollowPath_FeedbackMessage')
    finally:
        client.destroy()
