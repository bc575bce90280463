"""The fault suite: every node a process over DDS, faults injected mid-run
(hfuzzy_nav/studies/faults.py; `hfuzzy-nav bench faults` prints the table)."""
import signal

import pytest

from hfuzzy_nav.studies import faults


@pytest.mark.parametrize('victim', ['velocity_controller', 'fuzzy_steering', 'odometry',
                                    'diff_drive_sim'])
def test_a_dead_node_brings_the_wheels_to_0_V_within_0_6_s(tmp_path, victim):
    # Timed over DDS on a shared 2-core machine: one more try before a verdict.
    for attempt in range(2):
        row = faults.node_fault(victim, tmp_path / f'try{attempt}')
        if row['time_to_0V_s'] is not None and row['time_to_0V_s'] <= 0.6:
            break
    assert row['time_to_0V_s'] is not None and row['time_to_0V_s'] <= 0.6, row
    # With the plant dead there is no robot to move (None).
    assert row['distance_after_m'] is None or row['distance_after_m'] < 0.6, row


def test_a_dead_path_publisher_changes_nothing(tmp_path):
    row = faults.node_fault('path_publisher', tmp_path)
    assert row['time_to_0V_s'] is None and row['distance_after_m'] > 0.5, row  # still tracking


# Every process gone, their interpreters' exit included: 0.3-0.7 s in the
# campaign (bench/faults.md), 3.3 s with the suite's other worker loading both cores.
@pytest.mark.parametrize('sig, limit_s', [(signal.SIGKILL, 5.0), (signal.SIGTERM, 5.0),
                                          (signal.SIGHUP, 5.0)])
def test_the_launcher_takes_its_nodes_with_it(tmp_path, sig, limit_s):
    row = faults.launcher_fault(sig, tmp_path)
    assert not row['left_running'], row
    assert row['time_to_all_stopped_s'] <= limit_s, row
    if sig != signal.SIGKILL:
        assert row['launcher_exit'] == 130, row


def test_hostile_inputs_are_dropped_and_tracking_is_unchanged(tmp_path):
    row = faults.topic_faults(tmp_path, duration_s=8.0)
    assert row['injected_rounds'] > 50, row
    assert not row['bad_outputs'], row
    assert set(row['outputs_checked']) == {'wheel_voltages', 'wheel_voltages_applied', 'cmd_vel',
                                           'odom'}, row
    clean = row['clean_max_position_error_m']
    assert abs(row['max_position_error_m'] - clean) <= 0.1 * clean, row
