"""/diagnostics from every node of the graph at 1 Hz: a level, and the input
ages, rates, saturation share and latency an operator reads."""
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

from test_follow_path import graph  # noqa: F401 - the fixture: the graph with the simulated base

EXPECTED = {
    'diff_drive_sim': {'real_time_factor', 'latency_p99_ms'},
    'odometry': {'odom rate Hz', 'joint_states age s'},
    'velocity_controller': {'output rate Hz', 'joint_states age s', 'cmd_vel age s',
                            'saturated share', 'max latency s'},
    'fuzzy_steering': {'odom age s', 'tracking', 'command limited'},
}


def test_every_node_reports_at_1_hz_with_its_figures(probe, graph):  # noqa: F811
    seen = []
    probe.node.create_subscription(DiagnosticArray, '/diagnostics',
                                   lambda m: seen.append((time.monotonic(), m)), 50)
    probe.spin_until(lambda: set(EXPECTED) <= {s.hardware_id for _, m in seen for s in m.status},
                     20.0, 'a report from every node')
    seen.clear()
    probe.spin_for(3.6)
    for name, keys in EXPECTED.items():
        reports = [(t, s) for t, m in seen for s in m.status if s.hardware_id == name]
        assert len(reports) >= 3, f'{name}: {len(reports)} reports in 3.6 s'
        gaps = [b[0] - a[0] for a, b in zip(reports, reports[1:])]
        assert all(0.5 < g < 1.6 for g in gaps), (name, gaps)
        status = reports[-1][1]
        assert status.level in (DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR)
        assert status.name.endswith(name) and status.message
        assert keys <= {v.key for v in status.values}, (name, [v.key for v in status.values])
    vc = [s for _, m in seen for s in m.status if s.hardware_id == 'velocity_controller'][-1]
    rate = float(next(v.value for v in vc.values if v.key == 'output rate Hz'))
    assert 80 <= rate <= 120      # one output per encoder reading at 100 Hz, idle commands included
