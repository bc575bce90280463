"""`hfuzzy-nav identify BAG`: a hidden-truth record written as a bag (as
diff_drive_sim publishes it), identified into a loadable robot.yaml; the
refusals are one line and exit 2."""
import numpy as np
import pytest
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from hfuzzy_nav import cli
from sim_plant.identification import DEFAULT_KEYS, get_value
from hfuzzy_nav.bags.bag import BagWriter
from hfuzzy_nav.sysid.identify import applied_per_interval, record_from_bag
from hfuzzy_nav.core.robot import default_robot_file, load_robot
from test_identification import excitation, hidden_truth, plant_record

JS = 'sensor_msgs/msg/JointState'
F64 = 'std_msgs/msg/Float64MultiArray'
T0_NS = 1_700_000_000_000_000_000


def write_bag(path, t, volts, angles, efforts=None, voltage_topic='/wheel_voltages_applied',
              log_time=None, keep_publish_time=True):
    """volts[k] applied over [t_k, t_k+1), published (as applied) just before the
    joint_states of t_k+1, as diff_drive_sim does. `log_time(publish_ns, topic)`
    gives a recorder's log time, kept with the publish time unless
    keep_publish_time is false (as a recorder that keeps none writes: the publish
    time is the log time then); without it the log time is the publish time."""
    w = BagWriter(path)
    js_topic = w.add_topic('/joint_states', JS)
    v_topic = w.add_topic(voltage_topic, F64) if voltage_topic else None
    out = []
    for k in range(len(t)):
        stamp = T0_NS + int(round(t[k] * 1e9))
        if k and v_topic is not None:
            out.append((v_topic, stamp - 1000, serialize_message(
                Float64MultiArray(data=[float(volts[k - 1][0]), float(volts[k - 1][1])]))))
        js = JointState()
        js.header.stamp.sec, js.header.stamp.nanosec = divmod(stamp, 10 ** 9)
        js.name = ['left_wheel_joint', 'right_wheel_joint']
        js.position = [float(angles[k][0]), float(angles[k][1])]
        if efforts is not None:
            js.effort = [float(efforts[k][0]), float(efforts[k][1])]
        out.append((js_topic, stamp, serialize_message(js)))
    rows = [(log_time(pub, topic.name) if log_time else pub, pub, topic, data)
            for topic, pub, data in out]
    for log, pub, topic, data in sorted(rows, key=lambda r: r[0]):   # the recorder's order
        w.write(topic, log, data, pub if log_time and keep_publish_time else None)
    w.close()


def run(capsys, *argv):
    code = cli.main(['identify', *map(str, argv)])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_identify_writes_a_loadable_robot(tmp_path, capsys):
    start = load_robot()
    truth = hidden_truth(start)
    t, volts = excitation(20.0)
    angles, efforts = plant_record(truth, t, volts)
    bag = tmp_path / 'excite'
    write_bag(bag, t, volts, angles, efforts)
    out_yaml, report = tmp_path / 'robot.yaml', tmp_path / 'report.json'
    code, out, err = run(capsys, bag, '--out', out_yaml, '--json', report)
    assert code == 0, err
    assert 'identification time' in out and 'validation' in out
    robot = load_robot(out_yaml)
    for key in DEFAULT_KEYS:
        true = get_value(truth, key)
        tol = 0.10 if key == 'payload_kg' else 0.05
        assert abs(get_value(robot, key) - true) <= tol * abs(true), key
    # Everything else as in the start file, comments kept.
    assert robot.wheel_radius_m == start.wheel_radius_m and robot.gear_ratio == start.gear_ratio
    assert '# r' in out_yaml.read_text()
    assert report.is_file()
    text = default_robot_file().read_text()
    assert text.count('\n') == out_yaml.read_text().count('\n')


def _one_line_exit_2(capsys, bag, reason):
    code, _, err = run(capsys, bag, '--out', bag.parent / 'never.yaml')
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and reason in lines[0], err
    assert not (bag.parent / 'never.yaml').exists()


def test_refusals_are_one_line_exit_2(tmp_path, capsys):
    truth = hidden_truth(load_robot())
    t, volts = excitation(6.0)
    angles, efforts = plant_record(truth, t, volts)
    write_bag(tmp_path / 'novolts', t, volts, angles, efforts, voltage_topic=None)
    _one_line_exit_2(capsys, tmp_path / 'novolts', 'no wheel_voltages')
    const = np.full_like(volts, 4.0)
    angles_c, efforts_c = plant_record(truth, t, const)
    write_bag(tmp_path / 'const', t, const, angles_c, efforts_c)
    _one_line_exit_2(capsys, tmp_path / 'const', 'too little excitation')
    bad = angles.copy()
    bad[200, 0] = np.nan
    write_bag(tmp_path / 'nan', t, volts, bad, efforts)
    _one_line_exit_2(capsys, tmp_path / 'nan', 'NaN samples')


def burst_recorder(publish_ns, topic):
    """A recorder that falls behind: it takes its messages in bursts every 0.3 s,
    all joint_states of a burst before its voltages (one callback per topic),
    logging each when its callback runs (as `record` did, and rosbag2 on sim
    time does): 1 us apart."""
    burst_ns = 300_000_000
    burst = -(-(publish_ns - T0_NS) // burst_ns)
    within = (publish_ns - T0_NS) % burst_ns // 1000
    return T0_NS + burst * burst_ns + (0 if topic.endswith('joint_states') else 150_000) + within


def test_a_lagging_recorder_cannot_move_a_voltage_to_another_interval(tmp_path):
    truth = hidden_truth(load_robot())
    t, volts = excitation(6.0)
    angles, efforts = plant_record(truth, t, volts)
    write_bag(tmp_path / 'lagged', t, volts, angles, efforts, log_time=burst_recorder)
    rec, _ = record_from_bag(tmp_path / 'lagged')
    # With publish times the voltages are those applied, interval by interval.
    assert rec.volts.shape == (len(t) - 1, 2)
    assert np.array_equal(rec.volts, np.asarray(volts)[:-1])
    assert np.allclose(rec.t_s, t - t[0], atol=1e-9)
    # The same log times without publish times: the log-time rule misplaces
    # voltages (what the fix is for: this must differ, or the test shows nothing).
    write_bag(tmp_path / 'log_times_only', t, volts, angles, efforts, log_time=burst_recorder,
              keep_publish_time=False)
    rec_old, _ = record_from_bag(tmp_path / 'log_times_only')
    first = int(np.flatnonzero(np.all(np.asarray(angles) == rec_old.angles_rad[0], axis=1))[0])
    truth = np.asarray(volts)[first:first + len(rec_old.volts)]
    wrong = np.any(rec_old.volts != truth, axis=1).mean()
    assert wrong > 0.2, wrong


def test_an_interval_takes_the_voltages_published_within_it():
    js = np.array([0, 10, 20, 30, 40])
    published = np.array([9, 15, 19, 41])           # two in (10, 20], none in (20, 40]
    volts = np.array([[1.0, -1.0], [2.0, -2.0], [4.0, -4.0], [8.0, -8.0]])
    got = applied_per_interval(js, published, volts)
    # One: itself; two: their mean; none: the first after, which covers the interval.
    assert got.tolist() == [[1.0, -1.0], [3.0, -3.0], [8.0, -8.0], [8.0, -8.0]]


def test_the_fit_is_set_beside_the_robot_the_bag_was_recorded_with():
    from hfuzzy_nav.sysid.identify import against_recorded
    rows = against_recorded({'payload_kg': 44.0, 'coulomb_friction_Nm': 0.75},
                            {'payload_kg': 40.0, 'wheel_radius_m': 0.1, 'coulomb_friction_Nm': 'x'})
    assert rows == [('payload_kg', 40.0, 44.0, pytest.approx(0.1))]
    assert against_recorded({'payload_kg': 44.0}, {}) == []
