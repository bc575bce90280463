"""A bad parameter file refuses to start with a clear message naming the key."""
import pytest

from ros_harness import NodeProc


def start_with(tmp_path, module, params_text):
    """(exit status, output) of `module` started with a params file of `params_text`."""
    path = tmp_path / 'test.params.yaml'
    path.write_text(params_text)
    proc = NodeProc(module, params_files=[path], log_dir=tmp_path)
    try:
        code = proc.wait(30)
    finally:
        proc.stop()
    return code, proc.output()


@pytest.mark.parametrize('module, params, key', [
    ('hfuzzy_nav.ros.odometry', '/**/odometry:\n  ros__parameters:\n    wheel_radius_m: -0.1\n',
     'wheel_radius_m'),
    ('hfuzzy_nav.ros.odometry', '/**:\n  ros__parameters:\n    odometry.integration: midpoint\n',
     'odometry.integration: must be one of euler, exact_arc'),
    ('hfuzzy_nav.ros.velocity_controller',
     '/**:\n  ros__parameters:\n    cmd_vel_timeout_s: "soon"\n', 'cmd_vel_timeout_s'),
    ('hfuzzy_nav.ros.fuzzy_steering',
     '/**:\n  ros__parameters:\n    steering.inputs.d_e.terms.PS: [0.5, 0.2, 0.4]\n',
     'steering.inputs.d_e.terms.PS'),
    ('hfuzzy_nav.ros.fuzzy_steering',
     '/**:\n  ros__parameters:\n    controller: fastest\n', 'parameter controller'),
    ('hfuzzy_nav.ros.diff_drive_sim',
     '/**:\n  ros__parameters:\n    left_motor.armature_resistance_ohm: 0.0\n',
     'left_motor.armature_resistance_ohm'),
])
def test_bad_parameter_file_refuses_to_start(tmp_path, module, params, key):
    code, out = start_with(tmp_path, module, params)
    assert code == 2, out
    assert key in out and 'Traceback' not in out, out


@pytest.mark.parametrize('module', ['hfuzzy_nav.ros.velocity_controller', 'hfuzzy_nav.ros.odometry',
                                    'hfuzzy_nav.ros.diff_drive_sim'])
def test_a_misspelt_key_is_refused_naming_the_nearest_valid_one(tmp_path, module):
    """ROS ignores a key no node declares; a typo would run the robot on a default."""
    code, out = start_with(tmp_path, module, '/**:\n  ros__parameters:\n    cmd_vel_timout_s: 1.0\n')
    assert code == 2, out
    assert 'cmd_vel_timout_s: no node declares it; did you mean cmd_vel_timeout_s?' in out, out
    assert 'Traceback' not in out and len(out.strip().splitlines()) == 1, out


def test_a_key_meant_for_another_node_is_accepted(tmp_path, probe):
    """`/**:` sections reach every node: a key some other node declares is not an error."""
    path = tmp_path / 'shared.params.yaml'
    path.write_text('/**:\n  ros__parameters:\n    cmd_vel_timeout_s: 1.0\n    mode: position\n')
    proc = NodeProc('hfuzzy_nav.ros.odometry', params_files=[path], log_dir=tmp_path)
    try:
        probe.spin_until(lambda: probe.node.count_publishers('/odom') > 0, 30.0, 'odometry')
        assert proc.proc.poll() is None, proc.output()
    finally:
        proc.stop()


def test_a_term_the_preset_does_not_define_is_refused(tmp_path):
    code, out = start_with(tmp_path, 'hfuzzy_nav.ros.fuzzy_steering',
                           '/**:\n  ros__parameters:\n    steering.inputs.d_e.terms.PX: [0.0, 0.2, 0.4]\n')
    assert code == 2, out
    assert 'steering.inputs.d_e.terms.PX: not a key of the preset; did you mean ' \
           'steering.inputs.d_e.terms.P' in out, out


def test_a_typo_in_robot_yaml_stops_the_nodes_that_read_it(tmp_path, monkeypatch):
    import shutil
    from ros_harness import ROOT
    config = tmp_path / 'config'
    shutil.copytree(ROOT / 'config', config)
    with open(config / 'robot.yaml', 'a') as fh:
        fh.write('paylod_kg: 50.0\n')
    monkeypatch.setenv('HFUZZY_NAV_CONFIG_DIR', str(config))
    code, out = start_with(tmp_path, 'hfuzzy_nav.ros.odometry', '/**:\n  ros__parameters: {}\n')
    assert code == 2 and 'paylod_kg: unknown key; did you mean payload_kg?' in out, out


def test_an_unknown_preset_names_the_parameter(tmp_path):
    code, out = start_with(tmp_path, 'hfuzzy_nav.ros.fuzzy_steering',
                           '/**:\n  ros__parameters:\n    controller: papr\n')
    assert code == 2 and 'parameter controller: papr: unknown controller' in out, out
