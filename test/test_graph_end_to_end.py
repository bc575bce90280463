"""The s_curve through the whole node graph, each node a process, over DDS in
this run's own domain: close to the in-process figure, every process gone;
the velocity-mode profile; a baseline as the graph's steering."""
import json
import re
import subprocess
import sys

from hfuzzy_nav.core.presets import load_preset
from hfuzzy_nav.core.scenarios import load_scenario
from hfuzzy_nav.sim.simulate import run_closed_loop
from ros_harness import ROOT, pid_alive
from hfuzzy_nav.core.robot import load_robot


def launch(*args, timeout=180):
    return subprocess.run([sys.executable, '-m', 'hfuzzy_nav.cli', 'launch', *map(str, args)],
                          capture_output=True, text=True, cwd=ROOT, timeout=timeout)


def started_pids(stdout):
    return [int(p) for p in re.findall(r'\(pid (\d+)\)', stdout)]


def test_s_curve_over_dds_matches_the_in_process_run(tmp_path):
    out = launch('s_curve', '--namespace', 'e2e', '--json', tmp_path / 'm.json',
                 '--log-dir', tmp_path / 'logs')
    assert out.returncode == 0, out.stdout + out.stderr
    graph = json.loads((tmp_path / 'm.json').read_text())
    sc = load_scenario('s_curve')
    local = run_closed_loop(sc, load_preset('paper'), load_robot()).metrics
    assert graph['max_position_error_m'] <= 1.5 * local['max_position_error_m']
    assert graph['max_position_error_m'] >= 0.5 * local['max_position_error_m']  # it really tracked
    assert graph['sim_duration_s'] >= 15.9
    # Rates and loop latency are printed at the end, and the loop kept its rate.
    assert 'achieved rates' in out.stdout and 'latency: p50' in out.stdout
    assert graph['rates_hz']['wheel_voltages'] > 90.0 and graph['rates_hz']['joint_states'] > 90.0
    assert graph['loop']['replies'] > 1000
    pids = started_pids(out.stdout)
    assert len(pids) == 5  # the four graph nodes and the path publisher
    assert not any(pid_alive(p) for p in pids)


def test_a_node_that_dies_is_named_and_the_launch_fails(tmp_path):
    params = tmp_path / 'bad.params.yaml'
    params.write_text((ROOT / 'config/hfuzzy_nav.params.yaml').read_text()
                      + '\n/**/velocity_controller:\n  ros__parameters:\n    cmd_vel_timeout_s: -1.0\n')
    out = launch('s_curve', '--params', params, '--log-dir', tmp_path / 'logs', timeout=90)
    assert out.returncode == 2
    assert 'node velocity_controller' in out.stderr and 'cmd_vel_timeout_s' in out.stderr and 'Traceback' not in out.stderr
    assert not any(pid_alive(p) for p in started_pids(out.stdout))


def test_velocity_mode_tracks_the_fig_6_profile_through_the_graph(tmp_path):
    out = launch('velocity_profile', '--json', tmp_path / 'v.json',
                 '--log-dir', tmp_path / 'logs')
    assert out.returncode == 0, out.stdout + out.stderr
    graph = json.loads((tmp_path / 'v.json').read_text())
    local = run_closed_loop(load_scenario('velocity_profile'), load_preset('paper'),
                            load_robot()).metrics
    assert graph['v_rms_error_mps'] <= 0.05
    assert graph['w_rms_error_radps'] <= 1.5 * local['w_rms_error_radps']
    assert graph['rates_hz']['cmd_vel'] > 50.0  # the profile was relayed as cmd_vel
    assert not any(pid_alive(p) for p in started_pids(out.stdout))


def test_baseline_runs_as_the_steering_of_the_node_graph(tmp_path):
    out = launch('s_curve', '--controller', 'kanayama', '--rate', '2', '--duration', '8',
                 '--json', tmp_path / 'g.json', '--log-dir', tmp_path / 'logs', timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr
    m = json.loads((tmp_path / 'g.json').read_text())
    # 0.0087 m in process; over DDS at rate 2 a loaded machine lags the loop
    # (0.076 m measured in a full-suite run): the bound says it tracks at all
    assert m['controller'] == 'kanayama' and m['max_position_error_m'] < 0.15
    assert (tmp_path / 'logs' / 'fuzzy_steering.log').is_file()
