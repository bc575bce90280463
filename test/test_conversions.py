"""ros/conversions.py: the pose count of a serialized Path, read from its bytes."""
import pytest
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from rclpy.serialization import serialize_message

from hfuzzy_nav.ros.conversions import path_pose_count


@pytest.mark.parametrize('frame', ['', 'o', 'od', 'odo', 'odom', 'map_frame', 'x' * 100])
@pytest.mark.parametrize('poses', [0, 1, 2, 37])
def test_the_pose_count_is_read_from_the_bytes_for_every_frame_padding(frame, poses):
    msg = Path()
    msg.header.frame_id = frame
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 345
    msg.poses = [PoseStamped() for _ in range(poses)]
    for k, p in enumerate(msg.poses):
        p.header.frame_id = frame[:k % 5]
    assert path_pose_count(serialize_message(msg)) == poses


def test_bytes_too_short_for_a_path_are_refused():
    raw = serialize_message(Path(header=Path().header))
    with pytest.raises(ValueError, match='not a nav_msgs/Path'):
        path_pose_count(raw[:10])
    long_frame = Path()
    long_frame.header.frame_id = 'f' * 40
    with pytest.raises(ValueError, match='frame_id of 41'):
        path_pose_count(serialize_message(long_frame)[:30])
