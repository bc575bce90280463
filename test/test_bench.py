"""The benchmarks produce their tables and figures (timing targets are shown
by the benchmarks themselves, not asserted here)."""
import json
import subprocess
import sys

from hfuzzy_nav.studies.bench import control_matrix, matrix_markdown, simpful_system
from hfuzzy_nav.core.presets import load_preset
from ros_harness import ROOT


def test_control_matrix_covers_every_case_and_controller():
    rows, cases = control_matrix(controllers=('paper', 'kanayama'), scenarios=['circle'],
                                 progress=False)
    assert len(cases) == 7 and len(rows) == 14
    md = matrix_markdown(rows, cases, controllers=('paper', 'kanayama'))
    for case in cases:
        assert f'| {case} |' in md and f'| circle | {case} |' in md
    # The perturbations really change the plant: the payload run differs from nominal.
    by = {(r['case'], r['controller']): r['metrics']['max_position_error_m'] for r in rows}
    assert by[('payload +50 kg', 'paper')] != by[('nominal', 'paper')]


def test_simpful_builds_the_same_steering_system():
    system = load_preset('paper').steering_system
    sim = simpful_system(system)
    for phi, d in ((0.3, 0.25), (-1.0, 0.7), (2.5, 0.05)):
        assert sim(phi, d) == tuple(__import__('pytest').approx(v, abs=1e-9)
                                    for v in system.evaluate(phi, d))


def test_bench_compute_writes_its_figures(tmp_path):
    out = subprocess.run([sys.executable, '-m', 'hfuzzy_nav.cli', 'bench', 'compute', '--no-graph',
                          '--batch-lanes', '20', '40', '--json', tmp_path / 'c.json'], capture_output=True, text=True, cwd=ROOT,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    figures = json.loads((tmp_path / 'c.json').read_text())
    for key in ('fs_scalar_us', 'fs_batch_us', 'simpful_us', 'speedup_vs_simpful', 'plant_step_us',
                's_curve_real_time_factor', 'graph_latency_p50_ms', 'graph_latency_p99_ms',
                'recorder_msgs_per_s', 'batch_sim_real_time_factor', 'scalar_sim_real_time_factor'):
        assert key in figures
    assert set(figures['batch_sim_real_time_factor']) == {'20', '40'}
    assert all(r > 0 for r in figures['batch_sim_real_time_factor'].values())
    assert figures['fs_scalar_us'] > 0 and figures['speedup_vs_simpful'] > 1
    assert 'targets:' in out.stdout and (tmp_path / 'c.txt').is_file()


def test_the_fault_table_says_what_each_kind_of_case_measured():
    from hfuzzy_nav.studies.faults import format_rows
    rows = [{'fault': 'odometry killed (SIGKILL)', 'reaction': 'r1', 'time_to_0V_s': 0.31,
             'distance_after_m': 0.33},
            {'fault': 'path_publisher killed (SIGKILL)', 'reaction': 'r2', 'time_to_0V_s': None,
             'distance_after_m': 1.42},
            {'fault': 'launcher sent SIGTERM', 'reaction': 'r3', 'time_to_all_stopped_s': 0.36,
             'distance_after_m': 0.0},
            {'fault': 'a huge path', 'reaction': 'r4', 'longest_cmd_vel_gap_s': 0.12,
             'longest_cmd_vel_gap_before_s': 0.02, 'refused': True, 'still_tracking': False,
             'distance_after_m': None},
            {'fault': 'a stall', 'reaction': 'r5', 'odom_error_before_m': 0.0012,
             'odom_error_after_m': 0.0064, 'bridged': True, 'distance_after_m': None},
            {'fault': 'a restart', 'reaction': 'r6', 'path_dropped': False,
             'distance_after_m': 1.1},
            {'fault': 'a second launch', 'reaction': 'r7', 'refused': True,
             'time_to_refusal_s': 2.76, 'still_tracking': True, 'distance_after_m': None},
            {'fault': 'a rogue', 'reaction': 'r8', 'time_to_0V_s': 0.04, 'named_in_log': False,
             'distance_after_m': 0.09}]
    lines = format_rows(rows).splitlines()
    assert lines[2] == '| odometry killed (SIGKILL) | r1 | 0 V after 0.31 s | 0.33 m |'
    assert '| no stop: still tracking | 1.42 m |' in lines[3]
    assert '| all nodes gone after 0.36 s | 0.00 m |' in lines[4]
    assert lines[5] == ('| a huge path | r4 | longest cmd_vel gap 0.12 s (0.02 s in the 3 s '
                        'before); refused, NOT tracking | n/a |')
    assert '| odom off the truth 1.2 mm before, 6.4 mm 1 s after; bridged a gap (WARN) |' \
        in lines[6]
    assert '| path NOT dropped; the new robot went 1.10 m in 3 s | 1.10 m |' in lines[7]
    assert '| refused after 2.76 s; the running graph still tracking | n/a |' in lines[8]
    assert '| 0 V after 0.04 s; NOT named in the log | 0.09 m |' in lines[9]
