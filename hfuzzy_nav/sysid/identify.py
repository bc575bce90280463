"""`hfuzzy-nav identify BAG`: the plant's parameters fitted to a recorded run
(wheel_voltages_applied, or wheel_voltages, and joint_states), validated on
the held-out end of the bag, written as a robot.yaml that `--robot` accepts."""
import math
import re
import time
from pathlib import Path

import numpy as np

from hfuzzy_nav.core.errors import HfuzzyError
from sim_plant.identification import DEFAULT_KEYS, Record, identify, simulate_record
from hfuzzy_nav.bags.bag import BagError, BagReader, decode, warn_stderr
from hfuzzy_nav.core.robot import default_robot_file, load_robot


def _find(reader, name):
    hits = sorted(t for t in reader.topics if t == '/' + name or t.endswith('/' + name))
    return hits[0] if hits else None


def _sides(names):
    """Indices of the left and right wheel in a JointState's names."""
    names = [str(n).lower() for n in names]
    left = [i for i, n in enumerate(names) if 'left' in n]
    right = [i for i, n in enumerate(names) if 'right' in n]
    if len(left) == 1 and len(right) == 1:
        return left[0], right[0]
    return 0, 1


class _Joints:
    def __init__(self, name, position, velocity, effort, stamp_ns=0):
        self.name, self.position, self.velocity, self.effort = name, position, velocity, effort
        self.stamp_ns = stamp_ns      # integer ns: a float of epoch seconds keeps only 0.2 us


def _parse_joint_state(data):
    """A JointState from its CDR bytes, read field by field: rosbags refuses those
    whose float64 arrays are partly empty (an empty effort, as drivers without
    current sensing publish), whose sizes its fixed layout does not expect."""
    import struct
    little = data[1] == 1
    e = '<' if little else '>'
    body = memoryview(data)[4:]
    pos = 0

    def align(n):
        nonlocal pos
        pos += (-pos) % n

    def u32():
        nonlocal pos
        align(4)
        (v,) = struct.unpack_from(e + 'I', body, pos)
        pos += 4
        return v

    def string():
        nonlocal pos
        n = u32()
        out = bytes(body[pos:pos + n]).rstrip(b'\0').decode('utf-8', 'replace')
        pos += n
        return out

    def doubles():
        nonlocal pos
        n = u32()
        if n == 0:
            return []
        align(8)
        out = list(struct.unpack_from(e + f'{n}d', body, pos))
        pos += 8 * n
        return out

    sec, nanosec = u32(), u32()
    string()                                   # header.frame_id
    names = [string() for _ in range(u32())]
    return _Joints(names, doubles(), doubles(), doubles(), sec * 10 ** 9 + nanosec)


def _joint_state(message):
    try:
        msg = decode(message)
        return _Joints(msg.name, msg.position, msg.velocity, msg.effort,
                       msg.header.stamp.sec * 10 ** 9 + msg.header.stamp.nanosec)
    except BagError:
        try:
            return _parse_joint_state(message.data)
        except Exception:  # noqa: BLE001 - not a JointState either way: the decode error
            raise BagError(f'{message.topic} at {message.log_time_ns * 1e-9:.3f} s: not a valid '
                           f'{message.msgtype}') from None


def _publish_times_recorded(reader, topics):
    """True when every message of `topics` carries a publish time and they are
    not just copies of the log times (bags written before publish times were
    kept, or by writers that leave it 0 or equal to the log time)."""
    differs = False
    for m in reader.messages(list(topics)):
        if m.publish_time_ns <= 0:
            return False
        differs = differs or m.publish_time_ns != m.log_time_ns
    return differs


def applied_per_interval(js_publish, v_publish, volts):
    """Per interval (js_publish[i], js_publish[i+1]] the applied voltage: the one
    published within it (the mean when several were), else the first published
    after it, which covers it (the last one when none follows)."""
    lo = np.searchsorted(v_publish, js_publish[:-1], side='right')
    hi = np.searchsorted(v_publish, js_publish[1:], side='right')
    out = volts[np.minimum(hi, len(volts) - 1)].copy()
    for i in np.flatnonzero(hi > lo):
        out[i] = volts[lo[i]] if hi[i] - lo[i] == 1 else volts[lo[i]:hi[i]].mean(axis=0)
    return out


def record_from_bag(bag, strict=False):
    """(Record, voltage topic) from a bag: one sample per joint_states message,
    the voltage over each interval. wheel_voltages_applied is published by the
    base after the period it was applied over, so when the bag holds publish
    times (the publisher's own stamps, as rosbag2 and `record` write them) an
    interval takes those published within it (their mean; the first after it
    when none): the recorder's lag cannot move a voltage to another interval.
    Without publish times: the first applied logged after the interval's
    middle. wheel_voltages (commands): the last one logged before the interval
    starts (0 V before the first)."""
    reader = BagReader(bag, strict=strict, warn=warn_stderr)
    volt_topic = _find(reader, 'wheel_voltages_applied') or _find(reader, 'wheel_voltages')
    if volt_topic is None:
        raise BagError(f'{bag}: no wheel_voltages_applied or wheel_voltages recorded: '
                       'nothing to identify from')
    js_topic = _find(reader, 'joint_states')
    if js_topic is None:
        raise BagError(f'{bag}: no joint_states recorded')
    applied = volt_topic.endswith('wheel_voltages_applied')
    vt, vp, vv = [], [], []
    for m in reader.messages([volt_topic]):
        msg = decode(m)
        if len(msg.data) == 2:
            vt.append(m.log_time_ns)
            vp.append(m.publish_time_ns)
            vv.append((float(msg.data[0]), float(msg.data[1])))
    if len(vt) < 2:
        raise BagError(f'{bag}: {volt_topic} holds fewer than two 2-value messages')
    t, jp, stamps, pos, vel, eff = [], [], [], [], [], []
    sides = None
    for m in reader.messages([js_topic]):
        msg = _joint_state(m)
        if sides is None:
            sides = _sides(msg.name)
        i, j = sides
        n = max(i, j) + 1
        t.append(m.log_time_ns)
        jp.append(m.publish_time_ns)
        stamps.append(msg.stamp_ns)
        pos.append((msg.position[i], msg.position[j]) if len(msg.position) >= n else None)
        vel.append((msg.velocity[i], msg.velocity[j]) if len(msg.velocity) >= n else None)
        eff.append((msg.effort[i], msg.effort[j]) if len(msg.effort) >= n else None)
    if len(t) < 2:
        raise BagError(f'{bag}: {js_topic} holds fewer than two messages')
    # Times in integer ns until the end (epoch seconds as floats keep 0.2 us).
    vt, vv, t = np.array(vt, np.int64), np.array(vv), np.array(t, np.int64)
    period = float(np.median(np.diff(t)))
    by_publish = applied and _publish_times_recorded(reader, (volt_topic, js_topic))
    if by_publish:
        # The publisher's order is exact: sort each stream by it (the log order
        # of one stream can differ when the recorder takes receipt times).
        vp = np.array(vp, np.int64)
        order = np.argsort(vp, kind='stable')
        vp, vv = vp[order], vv[order]
        jp = np.array(jp, np.int64)
        order = np.argsort(jp, kind='stable')
        jp = jp[order]
        t = t[order]
        stamps, pos, vel, eff = ([rows[k] for k in order] for rows in (stamps, pos, vel, eff))
        # From the last joint_states before the first voltage to the first after the last.
        first = max(int(np.searchsorted(jp, vp[0])) - 1, 0)
        last = min(int(np.searchsorted(jp, vp[-1], side='right')), len(jp) - 1)
        idx = np.arange(first, last + 1)
    else:
        # Only the span the voltages cover.
        if applied:
            keep = (t >= vt[0] - 1.01 * period) & (t <= vt[-1] + 0.5 * period)
        else:
            keep = t >= vt[0] - 1
        idx = np.flatnonzero(keep)
    if idx.size < 2:
        raise BagError(f'{bag}: {js_topic} and {volt_topic} do not overlap in time')
    t = t[idx]

    def column(rows):
        rows = [rows[k] for k in idx]
        if any(r is None for r in rows):
            return None
        return np.array(rows, float)

    if by_publish:
        volts = applied_per_interval(jp[idx], vp, vv)
    elif applied:
        k = np.searchsorted(vt, t[:-1] + (t[1:] - t[:-1]) // 2)
        volts = vv[np.minimum(k, len(vt) - 1)]
    else:
        k = np.searchsorted(vt, t[:-1] + 1, side='right') - 1
        volts = np.where(k[:, None] >= 0, vv[np.maximum(k, 0)], 0.0)
    # The samples' times: the encoder stamps when they are usable (the reading's
    # own time, free of the recorder's receipt jitter), else the publish times
    # when recorded, else the log times.
    st = np.array(stamps, np.int64)[idx]
    steps = np.diff(st)
    if st[0] > 0 and np.all(steps > 0) and np.all(steps < 10.0 * max(period, 1e6)):
        t = st
    elif by_publish:
        t = jp[idx]
    rec = Record((t - t[0]) * 1e-9, volts, column(pos), column(vel), column(eff))
    if rec.angles_rad is None and rec.speeds_radps is None:
        raise BagError(f'{bag}: {js_topic} has neither positions nor velocities for both wheels')
    return rec, volt_topic


def write_robot_yaml(start_file, values, out):
    """The start file with `values` ({dotted key: value}) replaced in place (comments
    kept), checked by loading it back."""
    lines = Path(start_file).read_text().splitlines(keepends=True)
    todo = dict(values)
    block = None
    for n, line in enumerate(lines):
        body = line.rstrip('\r\n')
        nl = line[len(body):]
        m = re.match(r'^([ ]*)([A-Za-z_][A-Za-z0-9_]*)[ ]*:[ ]*([^#]*?)[ ]*(#.*)?$', body)
        if not m:
            continue
        indent, key, value, comment = m.groups()
        if not indent:
            block = key if not value else None
            dotted = key
        else:
            dotted = f'{block}.{key}' if block else None
        if dotted in todo and value:
            head = f'{indent}{key}: {todo.pop(dotted):.6g}'
            pad = ' ' * max(1, body.index('#') - len(head)) if comment else ''
            lines[n] = f'{head}{pad}{comment or ""}{nl}'
    for key, value in todo.items():   # not in the start file: appended
        if '.' in key:
            raise HfuzzyError(f'{start_file}: no {key} to replace')
        lines.append(f'{key}: {value:.6g}   # identified\n')
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    Path(out).write_text(''.join(lines))
    return load_robot(out)


def _plots(rec, result, plots_dir):
    try:
        import matplotlib
        matplotlib.use('Agg')
        import matplotlib.pyplot as plt
    except ImportError:
        print('plots: matplotlib not installed, skipped')
        return
    from sim_plant.identification import _measured_speeds
    speeds, _ = simulate_record(result.robot, rec)
    meas = _measured_speeds(rec)
    t = rec.t_s[1:]
    split = rec.t_s[result.fit_samples]
    Path(plots_dir).mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(10, 6))
    for j, (ax, side) in enumerate(zip(axes, ('left', 'right'))):
        ax.plot(t, meas[:, j], lw=0.6, label='recorded')
        ax.plot(t, speeds[:, j], lw=0.8, label='identified model')
        ax.axvline(split, color='k', ls='--', lw=0.8)
        ax.set_ylabel(f'{side} wheel, rad/s')
        ax.legend(loc='upper right')
    axes[1].set_xlabel('t, s (fit | validation)')
    fig.tight_layout()
    path = Path(plots_dir) / 'identify_speeds.png'
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f'plot: {path}')


def against_recorded(values, recorded):
    """[(key, recorded value, fitted value, fitted / recorded - 1)] for the
    fitted keys the bag's provenance gives a robot value for."""
    out = []
    for key, fitted in values.items():
        was = recorded.get(key)
        if isinstance(was, (int, float)) and not isinstance(was, bool):
            out.append((key, float(was), float(fitted), fitted / was - 1.0 if was else math.inf))
    return out


def identify_command(bag, robot_file=None, fit=None, out='robot.yaml', json_path=None,
                     plots_dir=None, strict=False):
    wall0 = time.perf_counter()
    start_file = robot_file or default_robot_file()
    start = load_robot(start_file)
    keys = tuple(k.strip() for k in fit.split(',') if k.strip()) if fit else DEFAULT_KEYS
    rec, topic = record_from_bag(bag, strict)
    try:
        result = identify(rec, start, keys)
    except ValueError as exc:
        raise HfuzzyError(f'{bag}: {exc}') from None
    print(f'{bag}: {rec.t_s.size} joint_states samples, voltages from {topic}, '
          f'effort {"used" if result.used_effort else "not recorded"}')
    print(result.table())
    from hfuzzy_nav.core import provenance
    # the reader above warned of any damage already
    recorded = provenance.robot_values(BagReader(bag, strict=strict).provenance()) or {}
    compared = against_recorded(result.values, recorded)
    if compared:
        print('the robot the run was recorded with (the bag\'s provenance), against the fit:')
        for key, was, fitted, rel in compared:
            print(f'  {key:42s} {was:11.5g} -> {fitted:11.5g} ({rel:+.1%})')
    else:
        print(f'note: {bag} does not say which robot it was recorded with: nothing to compare')
    write_robot_yaml(start_file, result.values, out)
    print(f'robot: {out} (from {start_file}, the fitted values replaced)')
    if json_path:
        from hfuzzy_nav.reports.result_files import write_json
        write_json(json_path, dict(result.as_dict(), bag=str(bag), robot_file=str(out),
                                   recorded_robot={k: was for k, was, _, _ in compared}))
        print(f'report: {json_path}')
    if plots_dir:
        _plots(rec, result, plots_dir)
    print(f'identification time: {time.perf_counter() - wall0:.2f} s')
    return result
