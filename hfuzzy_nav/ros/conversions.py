"""Between ROS messages and the core's plain numbers (messages only, no rclpy)."""
import math
import struct

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, Quaternion
from nav_msgs.msg import Odometry, Path

from hfuzzy_nav.core.reference import SampledReference
from hfuzzy_nav.core.scenarios import MAX_DURATION_S
from hfuzzy_nav.ros.graph import MAX_PATH_POSES

MAX_COORDINATE_M = 1e6      # poses (paths, odometry, corrections) beyond this are refused


def path_pose_count(raw):
    """The number of poses of a serialized nav_msgs/Path (CDR), read from its
    header without deserializing it: a path too long is refused from this,
    before any of it is turned into Python objects. ValueError for bytes too
    short to be a Path. CDR: a 4-byte encapsulation (its second byte 1 for
    little endian), then the header (stamp: 2 x 4 bytes; frame_id: a 4-byte
    length, the bytes, padding to 4), then the poses' 4-byte count."""
    if len(raw) < 16:
        raise ValueError(f'{len(raw)} bytes are not a nav_msgs/Path')
    order = '<' if raw[1] == 1 else '>'
    (frame_len,) = struct.unpack_from(order + 'I', raw, 4 + 8)
    at = 8 + 4 + frame_len
    at += -at % 4
    if 4 + at + 4 > len(raw):
        raise ValueError(f'{len(raw)} bytes are not a nav_msgs/Path (frame_id of {frame_len})')
    return struct.unpack_from(order + 'I', raw, 4 + at)[0]


def stamp_to_s(stamp):
    return stamp.sec + stamp.nanosec * 1e-9


def s_to_stamp(t_s):
    sec = math.floor(t_s)
    nanosec = int(round((t_s - sec) * 1e9))
    if nanosec >= 1_000_000_000:
        sec, nanosec = sec + 1, nanosec - 1_000_000_000
    return Time(sec=int(sec), nanosec=nanosec)


def yaw_to_quaternion(yaw):
    return Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * yaw), w=math.cos(0.5 * yaw))


def quaternion_to_yaw(q):
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def planar_pose(pose):
    """(x, y, yaw) of a geometry_msgs/Pose, or None when any of them is not finite."""
    x, y, yaw = pose.position.x, pose.position.y, quaternion_to_yaw(pose.orientation)
    return (x, y, yaw) if math.isfinite(x) and math.isfinite(y) and math.isfinite(yaw) else None


def reference_to_path(sampled, start_time_s, frame_id='odom'):
    """A nav_msgs/Path whose pose stamps are when the robot should be there."""
    msg = Path()
    msg.header.frame_id = frame_id
    msg.header.stamp = s_to_stamp(start_time_s)
    for t, x, y, th in zip(sampled.t, sampled.x, sampled.y, sampled.theta):
        ps = PoseStamped()
        ps.header.frame_id = frame_id
        ps.header.stamp = s_to_stamp(start_time_s + float(t))
        ps.pose.position.x, ps.pose.position.y = float(x), float(y)
        ps.pose.orientation = yaw_to_quaternion(float(th))
        msg.poses.append(ps)
    return msg


def path_arrays(msg, max_poses=MAX_PATH_POSES):
    """(stamps s, xs, ys, yaws) of a nav_msgs/Path, checked: 2 to max_poses
    poses, finite coordinates within MAX_COORDINATE_M. Raises ValueError."""
    if not 2 <= len(msg.poses) <= max_poses:
        raise ValueError(f'a reference path needs 2 to {max_poses} poses, got {len(msg.poses)}')
    t = [stamp_to_s(p.header.stamp) for p in msg.poses]
    xs = [p.pose.position.x for p in msg.poses]
    ys = [p.pose.position.y for p in msg.poses]
    th = [quaternion_to_yaw(p.pose.orientation) for p in msg.poses]
    if not all(math.isfinite(v) for v in th) or not all(
            -MAX_COORDINATE_M <= v <= MAX_COORDINATE_M for v in xs + ys):
        raise ValueError('reference path has NaN, infinite or out-of-range (> 1e6 m) coordinates')
    return t, xs, ys, th


def timed_path_to_reference(t, xs, ys, th):
    """(SampledReference with times relative to the first pose, start time s)
    of path_arrays() whose stamps are when the robot should be there."""
    t0 = t[0]
    rel = [ti - t0 for ti in t]
    if any(b <= a for a, b in zip(rel, rel[1:])):
        raise ValueError('reference path pose stamps must increase strictly (or be all equal: '
                         'an untimed path)')
    if rel[-1] > MAX_DURATION_S:
        raise ValueError(f'reference path lasts {rel[-1]:.0f} s: at most {MAX_DURATION_S:g} s')
    return SampledReference(rel, xs, ys, th), t0


def path_to_reference(msg):
    """timed_path_to_reference(*path_arrays(msg)). Raises ValueError for a path
    the steering cannot follow (fewer than two poses, times not increasing,
    non-finite values)."""
    return timed_path_to_reference(*path_arrays(msg))


def odometry_msg(stamp, frame_id, child_frame_id, x, y, theta, v, w, pose_var, twist_var):
    """nav_msgs/Odometry with pose, twist and diagonal covariances filled."""
    msg = Odometry()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.child_frame_id = child_frame_id
    msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
    msg.pose.pose.orientation = yaw_to_quaternion(theta)
    msg.twist.twist.linear.x = v
    msg.twist.twist.angular.z = w
    pc = [0.0] * 36
    tc = [0.0] * 36
    for k in range(6):
        pc[7 * k] = pose_var[k]
        tc[7 * k] = twist_var[k]
    msg.pose.covariance = pc
    msg.twist.covariance = tc
    return msg
