"""Analysis of a recorded run: the bag's reference path against its ground
truth (or its odometry when there is none), with the metrics of `sim`."""
from dataclasses import dataclass

import numpy as np

from hfuzzy_nav.bags.bag import BagError, BagReader, decode, warn_stderr
from hfuzzy_nav.core.metrics import tracking_metrics
from hfuzzy_nav.core.reference import SampledReference
from hfuzzy_nav.ros.conversions import path_to_reference, quaternion_to_yaw


@dataclass
class RunData:
    reference: SampledReference   # times relative to start_s
    start_s: float
    truth: np.ndarray              # t (relative), x, y, theta, v, w
    truth_topic: str
    odom: np.ndarray               # the dead-reckoned estimate, same columns (may be empty)
    cmd: np.ndarray                # t, v, w of cmd_vel
    volts: np.ndarray              # t, left_V, right_V
    provenance: dict = None        # what the run was made of (core/provenance.py), {} if unknown


def _odometry_rows(reader, topic):
    rows = []
    for m in reader.messages([topic]):
        msg = decode(m)
        p, tw = msg.pose.pose, msg.twist.twist
        rows.append((msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9, p.position.x,
                     p.position.y, quaternion_to_yaw(p.orientation), tw.linear.x, tw.angular.z))
    return np.array(rows).reshape(-1, 6)


def _find(reader, name):
    """The bag's topic whose name ends with `name` (any namespace)."""
    hits = sorted(t for t in reader.topics if t == '/' + name or t.endswith('/' + name))
    return hits[0] if hits else None


def load_run(bag, strict=False):
    """The run in `bag`; damaged chunks are skipped with a warning (or refused, `strict`)."""
    reader = BagReader(bag, strict=strict, warn=warn_stderr)
    # fuzzy_steering's followed_path is the path as it followed it, timed (an
    # untimed path from a planner with its time law); else the path as sent.
    path_topic = _find(reader, 'followed_path') or _find(reader, 'reference_path')
    if path_topic is None:
        raise BagError(f'{bag}: no followed_path or reference_path topic: nothing to compare '
                       'against')
    reference = start = None
    path_frame = None
    for m in reader.messages([path_topic]):
        msg = decode(m)  # rosbags' Path has the attributes path_to_reference reads
        if msg.poses:
            path_frame = msg.header.frame_id.lstrip('/')
            try:
                reference, start = path_to_reference(msg)
            except ValueError as exc:
                raise BagError(f'{bag}: reference path unusable: {exc}') from None
    if reference is None:
        raise BagError(f'{bag}: {path_topic} holds no poses')
    truth_topic = _find(reader, 'ground_truth/odom') or _find(reader, 'odom')
    if truth_topic is None:
        raise BagError(f'{bag}: neither ground_truth/odom nor odom recorded')
    for m in reader.messages([truth_topic]):
        frame = decode(m).header.frame_id.lstrip('/')
        if frame and path_frame and frame != path_frame:
            raise BagError(f'{bag}: {path_topic} is in {path_frame!r} but {truth_topic} in '
                           f'{frame!r}: no transform is applied, so they cannot be compared')
        break
    truth = _odometry_rows(reader, truth_topic)
    odom_topic = _find(reader, 'odom') if truth_topic.endswith('ground_truth/odom') else None
    odom = _odometry_rows(reader, odom_topic) if odom_topic and odom_topic != truth_topic \
        else np.zeros((0, 6))
    cmd_rows, volt_rows = [], []
    cmd_topic, volt_topic = _find(reader, 'cmd_vel'), _find(reader, 'wheel_voltages')
    for m in reader.messages([t for t in (cmd_topic, volt_topic) if t]):
        msg = decode(m)
        if m.topic == cmd_topic:
            twist = getattr(msg, 'twist', msg)     # Twist or TwistStamped
            cmd_rows.append((m.log_time_ns * 1e-9, twist.linear.x, twist.angular.z))
        elif len(msg.data) == 2:
            volt_rows.append((m.log_time_ns * 1e-9, msg.data[0], msg.data[1]))
    for rows in (truth, odom):
        rows[:, 0] -= start
    cmd = np.array(cmd_rows).reshape(-1, 3)
    volts = np.array(volt_rows).reshape(-1, 3)
    cmd[:, 0] -= start
    volts[:, 0] -= start
    return RunData(reference, start, truth, truth_topic, odom, cmd, volts, reader.provenance())


def analyze(bag, end_s=None, strict=False):
    """(metrics, RunData) over the run from the path's start to the last sample
    (or `end_s` seconds after the start)."""
    run = load_run(bag, strict)
    t = run.truth[:, 0]
    keep = t >= 0.0
    if end_s is not None:
        keep &= t <= end_s + 1e-9
    rows = run.truth[keep]
    if rows.shape[0] < 2:
        raise BagError(f'{bag}: no {run.truth_topic} samples after the path started')
    metrics = tracking_metrics(rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3], rows[:, 4],
                               rows[:, 5], run.reference)
    return metrics, run


def analyze_command(bag, json_path=None, plots_dir=None, strict=False):
    """`hfuzzy-nav analyze`: print the metrics, write JSON and the plots."""
    from hfuzzy_nav.core.metrics import format_table
    from hfuzzy_nav.reports.result_files import write_json
    from hfuzzy_nav.core import provenance
    metrics, run = analyze(bag, strict=strict)
    print(format_table(metrics, f'{bag}: {run.truth_topic} against the reference path'))
    made = run.provenance or {}
    if provenance.CONTROLLER in made:
        print(f"recorded with controller {made[provenance.CONTROLLER]} on scenario "
              f"{made.get(provenance.SCENARIO, '?')}")
    if json_path:
        write_json(json_path, dict(metrics, bag=str(bag), truth_topic=run.truth_topic))
        print(f'metrics: {json_path}')
    if plots_dir:
        from hfuzzy_nav.reports.plots import run_figures
        for path in run_figures(run, plots_dir, title=str(bag).rstrip('/').split('/')[-1]):
            print(f'plot: {path}')
