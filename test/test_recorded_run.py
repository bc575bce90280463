"""A recorded s_curve run of the node graph: read back by two readers, analysed
like the launcher measured it, replayed into a fresh odometry node and into the
plant model."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from nav_msgs.msg import Odometry
from rosbags.rosbag2 import Reader

from hfuzzy_nav.bags.bag import BagReader, decode
from ros_harness import ROOT, NodeProc, start_cli, wait_cli

COMPARED = ('max_position_error_m', 'rms_position_error_m', 'max_cross_track_error_m',
            'max_orientation_error_rad', 'v_rms_error_mps', 'w_rms_error_radps')


def cli(*args, timeout=240):
    return subprocess.run([sys.executable, '-m', 'hfuzzy_nav.cli', *map(str, args)],
                          capture_output=True, text=True, cwd=ROOT, timeout=timeout)


@pytest.fixture(scope='module')
def recorded(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('recorded')
    bag = tmp / 's_curve_bag'
    out = cli('launch', 's_curve', '--record', bag, '--json', tmp / 'launch.json',
              '--log-dir', tmp / 'logs')
    assert out.returncode == 0, out.stdout + out.stderr
    assert 'recorded' in out.stdout
    return bag, json.loads((tmp / 'launch.json').read_text()), tmp


def test_both_readers_find_every_message_with_types_and_times(recorded):
    bag, _, _ = recorded
    counts = BagReader(bag).counts()
    assert counts['/joint_states'] > 1500 and counts['/reference_path'] == 1
    with Reader(bag) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        seen = {}
        for c, t, _ in reader.messages():
            seen.setdefault(c.topic, []).append(t)
    assert types['/ground_truth/odom'] == 'nav_msgs/msg/Odometry'
    assert types['/wheel_voltages'] == 'std_msgs/msg/Float64MultiArray'
    assert {k: len(v) for k, v in seen.items() if v} == {k: v for k, v in counts.items() if v}
    mcap_file = next(bag.glob('*_0.mcap'))
    with open(mcap_file, 'rb') as fh:
        decoded = list(make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
            topics=['/ground_truth/odom']))
    assert [m.log_time for _, _, m, _ in decoded] == seen['/ground_truth/odom']
    stamps = [d.header.stamp.sec + d.header.stamp.nanosec * 1e-9 for _, _, _, d in decoded]
    assert np.all(np.diff(stamps) > 0)


def test_no_messages_dropped_at_the_graphs_rates(recorded):
    bag, _, _ = recorded
    stamps = np.array([decode(m).header.stamp.sec + decode(m).header.stamp.nanosec * 1e-9
                       for m in BagReader(bag).messages(['/joint_states'])])
    steps = np.round(np.diff(stamps) / 0.01).astype(int)
    assert np.all(steps == 1)  # every 10 ms encoder reading is in the bag


def test_analyze_matches_the_launcher_within_ten_percent_and_plots(recorded):
    bag, launched, tmp = recorded
    out = cli('analyze', bag, '--json', tmp / 'analysis.json', '--plots', tmp / 'plots')
    assert out.returncode == 0, out.stderr
    analysed = json.loads((tmp / 'analysis.json').read_text())
    for key in COMPARED:
        assert analysed[key] == pytest.approx(launched[key], rel=0.10, abs=1e-3), key
    for name in ('trajectory', 'errors', 'velocities', 'voltages'):
        png = tmp / 'plots' / f'{name}.png'
        assert png.is_file() and png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
        assert str(png) in out.stdout


def test_replayed_joint_states_reproduce_the_recorded_odometry(recorded, probe, procs):
    bag, _, tmp = recorded
    procs.append(NodeProc('hfuzzy_nav.ros.odometry', '-r', '__ns:=/replay', log_dir=tmp))
    replayed = probe.subscribe(Odometry, '/replay/odom')
    # The node's start can take seconds on a loaded box: play only once it listens.
    probe.spin_until(lambda: probe.node.count_subscribers('/replay/joint_states') >= 1
                     and probe.node.count_publishers('/replay/odom') >= 1, 60.0,
                     'the replay odometry node')
    play = start_cli('play', bag, '--rate', '2', '--topics', '/joint_states',
                     '--remap', '/joint_states:=/replay/joint_states', '--delay', '2.0')
    assert wait_cli(probe, play, 120.0) == 0, play.stderr.read().decode()
    recorded_odom = [decode(m) for m in BagReader(bag).messages(['/odom'])]
    by_stamp = {(o.header.stamp.sec, o.header.stamp.nanosec): o for o in recorded_odom}
    matched = [(by_stamp[(r.header.stamp.sec, r.header.stamp.nanosec)], r) for r in replayed
               if (r.header.stamp.sec, r.header.stamp.nanosec) in by_stamp]
    # On a loaded box the first replayed readings can be lost while play's publisher
    # matches (2.25 s of the run, measured on a 2-core box); the robot is still at rest then.
    # From the first match on, every reading must come through.
    first_rec = matched[0][0]
    after = [o for o in recorded_odom if stamp_s(o) >= stamp_s(first_rec)]
    print(f'\nmatched {len(matched)} of {len(recorded_odom)}; first at '
          f'{stamp_s(first_rec) - stamp_s(recorded_odom[0]):.2f} s into the recording')
    assert len(matched) >= 0.98 * len(after) and len(after) >= 0.5 * len(recorded_odom)
    assert math.hypot(first_rec.pose.pose.position.x - recorded_odom[0].pose.pose.position.x,
                      first_rec.pose.pose.position.y - recorded_odom[0].pose.pose.position.y) < 1e-6
    last_rec, last_rep = matched[-1]
    assert last_rep.pose.pose.position.x == pytest.approx(last_rec.pose.pose.position.x, abs=1e-9)
    assert last_rep.pose.pose.position.y == pytest.approx(last_rec.pose.pose.position.y, abs=1e-9)


def stamp_s(msg):
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def test_recorded_voltages_drive_the_plant_model_along_the_recorded_path(recorded):
    bag, _, tmp = recorded
    out = cli('plant', '--bag', bag, '--csv', tmp / 'model.csv')
    assert out.returncode == 0, out.stderr
    deviation = float(out.stdout.split('max ')[1].split(' m')[0])
    print(f'\nmodel against ground truth: max {deviation:.4f} m')
    # Same model: only the voltages' timing differs. The bag logs each wheel_voltages
    # when the recorder's callback ran, and a recorder behind by up
    # to 0.33 s (measured: its joint_states log times against their stamps) files
    # replies ticks late; held open loop over the 3 m S-curve, that drifts. Measured
    # on a 2-core box, 7 runs: 3 under 0.02 m, then 0.022, 0.034, 0.070 and 0.113 m.
    # The bound is under twice the worst of them.
    assert deviation < 0.2


def test_the_bag_says_what_the_run_was_made_of_and_plant_uses_its_robot(recorded):
    """The provenance is in metadata.yaml and on its topic; `plant --bag` replays
    with the recorded robot, and notes a --robot that differs from it."""
    import yaml
    from hfuzzy_nav.bags.bag import BagReader
    from hfuzzy_nav.core import provenance
    from hfuzzy_nav.core.robot import ROBOT_SCHEMA, load_robot_dict
    bag, _, tmp = recorded
    reader = BagReader(bag)
    prov = reader.provenance()
    assert prov[provenance.CONTROLLER] == 'paper' and prov[provenance.SCENARIO] == 's_curve'
    robot = provenance.robot_values(prov)
    assert robot == ROBOT_SCHEMA.check_tree(*load_robot_dict())
    assert [m.topic for m in reader.messages([provenance.TOPIC])] == [provenance.TOPIC]
    out = cli('plant', '--bag', bag)
    assert out.returncode == 0 and f'robot: as recorded in {bag}' in out.stdout, out.stderr
    other = tmp / 'heavier.yaml'
    data, _ = load_robot_dict()
    data['body_mass_kg'] = 150.0
    other.write_text(yaml.safe_dump(data))
    out = cli('plant', '--bag', bag, '--robot', other)
    assert 'recorded with another robot; differing: body_mass_kg 110.0 (bag) vs 150.0' \
        in out.stdout, out.stdout + out.stderr


def test_the_simulated_base_reports_wheel_efforts(recorded):
    """JointState.effort: each wheel's motor torque (N m), as current-measuring drivers give."""
    bag, _, _ = recorded
    efforts = np.array([list(decode(m).effort) for m in BagReader(bag).messages(['/joint_states'])])
    assert efforts.shape[1] == 2 and np.all(np.isfinite(efforts))
    assert np.abs(efforts).max() > 1.0          # driving the S-curve takes torque
