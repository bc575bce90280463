"""`hfuzzy-nav identify BAG`: a hidden-truth record written as a bag (as
diff_drive_sim publishes it), identified into a loadable robot.yaml; the
refusals are one line and exit 2."""
import numpy as np
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from hfuzzy_nav import cli
from sim_plant.identification import DEFAULT_KEYS, get_value
from hfuzzy_nav.tools.bag import BagWriter
from sim_plant.robot import default_robot_file, load_robot
from test_identification import excitation, hidden_truth, plant_record

JS = 'sensor_msgs/msg/JointState'
F64 = 'std_msgs/msg/Float64MultiArray'
T0_NS = 1_700_000_000_000_000_000


def write_bag(path, t, volts, angles, efforts=None, voltage_topic='/wheel_voltages_applied'):
    """volts[k] applied over [t_k, t_k+1), published (as applied) just before the
    joint_states of t_k+1, as diff_drive_sim does."""
    w = BagWriter(path)
    js_topic = w.add_topic('/joint_states', JS)
    v_topic = w.add_topic(voltage_topic, F64) if voltage_topic else None
    for k in range(len(t)):
        stamp = T0_NS + int(round(t[k] * 1e9))
        if k and v_topic is not None:
            w.write(v_topic, stamp - 1000, serialize_message(
                Float64MultiArray(data=[float(volts[k - 1][0]), float(volts[k - 1][1])])))
        js = JointState()
        js.header.stamp.sec, js.header.stamp.nanosec = divmod(stamp, 10 ** 9)
        js.name = ['left_wheel_joint', 'right_wheel_joint']
        js.position = [float(angles[k][0]), float(angles[k][1])]
        if efforts is not None:
            js.effort = [float(efforts[k][0]), float(efforts[k][1])]
        w.write(js_topic, stamp, serialize_message(js))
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
