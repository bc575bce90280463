"""A bad parameter file refuses to start with a clear message naming the key."""
import pytest

from ros_harness import NodeProc


@pytest.mark.parametrize('module, params, key', [
    ('hfuzzy_nav.nodes.odometry', '/**/odometry:\n  ros__parameters:\n    wheel_radius_m: -0.1\n',
     'wheel_radius_m'),
    ('hfuzzy_nav.nodes.odometry', '/**:\n  ros__parameters:\n    integration: midpoint\n',
     'integration'),
    ('hfuzzy_nav.nodes.velocity_controller',
     '/**:\n  ros__parameters:\n    cmd_vel_timeout_s: "soon"\n', 'cmd_vel_timeout_s'),
    ('hfuzzy_nav.nodes.fuzzy_steering',
     '/**:\n  ros__parameters:\n    steering.inputs.d_e.terms.PS: [0.5, 0.2, 0.4]\n',
     'steering.inputs.d_e.terms.PS'),
    ('hfuzzy_nav.nodes.fuzzy_steering',
     '/**:\n  ros__parameters:\n    controller_preset: fastest\n', 'controller_preset'),
    ('sim_plant.diff_drive_sim',
     '/**:\n  ros__parameters:\n    left_motor.armature_resistance_ohm: 0.0\n',
     'left_motor.armature_resistance_ohm'),
])
def test_bad_parameter_file_refuses_to_start(tmp_path, module, params, key):
    path = tmp_path / 'bad.params.yaml'
    path.write_text(params)
    proc = NodeProc(module, params_files=[path], log_dir=tmp_path)
    try:
        code = proc.wait(30)
    finally:
        proc.stop()
    out = proc.output()
    assert code == 2, out
    assert key in out and 'Traceback' not in out, out
