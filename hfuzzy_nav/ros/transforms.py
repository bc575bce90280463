"""tf2_msgs/TFMessage without tf2: building the transforms this package
broadcasts (odom -> base_link, map -> odom) and keeping the latest planar
transform of the one edge the steering needs (map -> odom). tf2_msgs comes
from ROS or, where it has no wheel, from scripts/build-interfaces."""
import math

from geometry_msgs.msg import TransformStamped

from hfuzzy_nav.ros.conversions import quaternion_to_yaw, yaw_to_quaternion

try:
    from tf2_msgs.msg import TFMessage
except ImportError:  # pragma: no cover - setup-venv builds it; a bare venv lacks it
    TFMessage = None


def transform_stamped(stamp, parent, child, x, y, theta):
    t = TransformStamped()
    t.header.stamp = stamp
    t.header.frame_id = parent
    t.child_frame_id = child
    t.transform.translation.x, t.transform.translation.y = float(x), float(y)
    t.transform.rotation = yaw_to_quaternion(float(theta))
    return t


def planar(transform):
    """(x, y, yaw) of a geometry_msgs/Transform, or None when not finite."""
    tr, q = transform.translation, transform.rotation
    pose = (tr.x, tr.y, quaternion_to_yaw(q))
    return pose if all(math.isfinite(v) for v in pose) else None


class TransformMissing(ValueError):
    """A path in a frame whose transform to the odometry frame is missing or stale."""


class EdgeListener:
    """The latest transform parent -> child seen on /tf or /tf_static; one from
    /tf goes stale `timeout_s` after its stamp (a static one never does)."""

    def __init__(self, parent, child, timeout_s=1.0):
        self.parent, self.child = parent.lstrip('/'), child.lstrip('/')
        self.timeout_s = timeout_s
        self.transform = None        # (x, y, theta)
        self.stamp_s = None
        self.static = False

    def on_message(self, msg, static=False):
        for t in msg.transforms:
            if t.header.frame_id.lstrip('/') == self.parent and t.child_frame_id.lstrip('/') == self.child:
                pose = planar(t.transform)
                if pose is not None:
                    self.transform, self.static = pose, static
                    self.stamp_s = t.header.stamp.sec + t.header.stamp.nanosec * 1e-9

    def on_static(self, msg):
        self.on_message(msg, static=True)

    def fresh(self, now_s):
        """The transform, or None when there is none or it is stale at `now_s`."""
        if self.transform is None:
            return None
        if self.static or now_s is None or now_s - self.stamp_s <= self.timeout_s:
            return self.transform
        return None
