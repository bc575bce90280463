"""Paths as a planner or RViz sends them (every stamp zero), the S-curve's
geometry, and cross-track errors against a path: for the tests that stand
in for Nav2 and for a real base, and for the path follower's unit tests
(so only untimed_path imports messages)."""
import numpy as np

from hfuzzy_nav.core.reference import SampledReference
from hfuzzy_nav.core.scenarios import load_scenario


def untimed_path(points, frame='odom'):
    """An RViz-style nav_msgs/Path: every stamp zero, orientations identity."""
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path
    msg = Path()
    msg.header.frame_id = frame
    for x, y in points:
        ps = PoseStamped()
        ps.header.frame_id = frame
        ps.pose.position.x, ps.pose.position.y = float(x), float(y)
        ps.pose.orientation.w = 1.0
        msg.poses.append(ps)
    return msg


def s_curve_points(spacing_m=0.05):
    """The s_curve scenario's geometry, sampled like a planner's path."""
    path = load_scenario('s_curve').reference.path
    n = int(path.length_m / spacing_m) + 1
    return [path.pose_at(min(k * spacing_m, path.length_m))[:2] for k in range(n)] + \
        [path.pose_at(path.length_m)[:2]]


def cross_track_m(points, xs, ys, extension_m=1.0):
    """Lateral distance of each (x, y) from the polyline through `points`, the
    polyline extended along its end tangents so that running past an end is
    along-track error, not cross-track."""
    px, py = np.array(points, dtype=float).T
    keep = np.concatenate([[True], np.hypot(np.diff(px), np.diff(py)) > 1e-9])
    px, py = px[keep], py[keep]
    heads = [(px[0], py[0], px[0] - px[1], py[0] - py[1]), (px[-1], py[-1], px[-1] - px[-2], py[-1] - py[-2])]
    (x0, y0, dx0, dy0), (x1, y1, dx1, dy1) = [(x, y, dx / np.hypot(dx, dy), dy / np.hypot(dx, dy))
                                              for x, y, dx, dy in heads]
    px = np.concatenate([[x0 + extension_m * dx0], px, [x1 + extension_m * dx1]])
    py = np.concatenate([[y0 + extension_m * dy0], py, [y1 + extension_m * dy1]])
    ref = SampledReference(np.arange(px.size, dtype=float), px, py, np.zeros(px.size))
    return ref.nearest(np.asarray(xs, dtype=float), np.asarray(ys, dtype=float))[0]
