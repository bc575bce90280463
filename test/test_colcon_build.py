"""The package builds with colcon (from PyPI) in a fresh workspace, every
node's executable lands where `ros2 run` looks, and each one starts. Then,
under the real `ros2` command (a full ROS install's, or the Jazzy sources in
../shared/ros2-jazzy installed by scripts/ros2-tools; skipped with the reason
where neither is), `ros2 launch hfuzzy_nav sim.launch.py` brings the graph
up, odom moves, a `ros2 action send_goal` to follow_path succeeds and a
Ctrl-C ends every process cleanly; `ros2 run` starts a node with the params
file and `ros2 param` reads and range-checks it."""
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from nav_msgs.msg import Odometry

from hfuzzy_nav.ros.graph import NODES
from ros_harness import ROOT, pid_alive

COLCON = Path(sys.executable).parent / 'colcon'
JAZZY_SOURCES = Path(os.environ.get('HFUZZY_ROS2_SOURCES') or ROOT.parent / 'shared' / 'ros2-jazzy')
TOOLS_SITE = ROOT / '.venv' / 'ros2-jazzy' / 'site'   # where scripts/ros2-tools installs
NO_DAEMON = ('--no-daemon', '--spin-time', '1')       # no ros2 daemon outlives the test


def project_files():
    out = subprocess.run(['git', 'ls-files', '--cached', '--others', '--exclude-standard'],
                         cwd=ROOT, capture_output=True, text=True, check=True)
    return [f for f in out.stdout.splitlines() if (ROOT / f).is_file()]


@pytest.fixture(scope='module')
def workspace(tmp_path_factory):
    if not COLCON.exists():
        pytest.fail(f'colcon is not installed in {COLCON.parent} (requirements-test.txt)')
    ws = tmp_path_factory.mktemp('ws')
    src = ws / 'src' / 'hfuzzy_nav'
    for f in project_files():
        (src / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / f, src / f)
    env = dict(os.environ, AMENT_PREFIX_PATH=str(Path(sys.executable).parent.parent))
    build = subprocess.run([str(COLCON), 'build'], cwd=ws, env=env, capture_output=True,
                           text=True, timeout=300)
    assert build.returncode == 0, build.stdout + build.stderr
    return ws


def test_every_node_executable_is_installed_where_ros2_run_looks(workspace):
    lib = workspace / 'install' / 'hfuzzy_nav' / 'lib' / 'hfuzzy_nav'
    for entry in NODES:
        exe = lib / entry.executable
        assert exe.is_file() and os.access(exe, os.X_OK), entry.name
    share = workspace / 'install' / 'hfuzzy_nav' / 'share' / 'hfuzzy_nav'
    assert (share / 'package.xml').is_file() and (share / 'launch' / 'sim.launch.py').is_file()
    assert (share / 'config' / 'rules' / 'paper_rules.yaml').is_file()
    assert (workspace / 'install' / 'hfuzzy_nav' / 'share' / 'ament_index' / 'resource_index'
            / 'packages' / 'hfuzzy_nav').is_file()


def test_every_installed_node_starts_and_stops_cleanly(workspace, tmp_path):
    install = workspace / 'install' / 'hfuzzy_nav'
    site = next((install / 'lib').glob('python3*/site-packages'))
    env = dict(os.environ, PYTHONPATH=str(site),
               AMENT_PREFIX_PATH=f'{install}:{Path(sys.executable).parent.parent}')
    procs, logs = {}, {}
    try:
        for name in (entry.executable for entry in NODES):
            # Output to a file: a pipe nobody reads fills up and blocks the node's exit.
            logs[name] = tmp_path / f'{name}.log'
            with open(logs[name], 'wb') as log:
                procs[name] = subprocess.Popen([str(install / 'lib' / 'hfuzzy_nav' / name),
                                                '--ros-args', '-r', '__ns:=/colcon_test'],
                                               env=env, cwd=workspace, stdout=log,
                                               stderr=subprocess.STDOUT)
        time.sleep(5.0)
        for name, p in procs.items():
            assert p.poll() is None, f'{name} exited: {logs[name].read_text(errors="replace")}'
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        codes = {}
        for name, p in procs.items():
            try:
                codes[name] = p.wait(15)
            except subprocess.TimeoutExpired:
                p.kill()
                codes[name] = f'still running 15 s after SIGINT (killed): ' \
                              f'{logs[name].read_text(errors="replace")[-2000:]}'
    # The installed copy found its config through the ament index (the path publisher
    # loads config/scenarios/s_curve.yaml) and every node shut down cleanly.
    assert codes == {name: 0 for name in procs}, codes


@pytest.fixture(scope='module')
def ros2_env(workspace):
    """The environment in which `ros2` runs, with the workspace's install on top."""
    install = workspace / 'install' / 'hfuzzy_nav'
    site = next((install / 'lib').glob('python3*/site-packages'))
    venv = Path(sys.executable).parent.parent
    path, pythonpath = os.environ.get('PATH', ''), [str(site)]
    if not shutil.which('ros2'):
        if not (JAZZY_SOURCES / 'launch.tar.gz').is_file():
            pytest.skip(f'no ros2 command and no Jazzy sources in {JAZZY_SOURCES} '
                        '(scripts/ros2-tools installs them from there; HFUZZY_ROS2_SOURCES '
                        'names another folder)')
        t0 = time.monotonic()
        # Niced: its C++ build must not starve the timed graphs of the other worker.
        out = subprocess.run(['nice', '-n', '15', str(ROOT / 'scripts' / 'ros2-tools'),
                              str(JAZZY_SOURCES)], capture_output=True, text=True, timeout=600)
        assert out.returncode == 0, out.stdout + out.stderr
        print(f'\nscripts/ros2-tools: {time.monotonic() - t0:.1f} s')
        path = f'{TOOLS_SITE / "bin"}{os.pathsep}{venv / "bin"}{os.pathsep}{path}'
        pythonpath.append(str(TOOLS_SITE))
    pythonpath += [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p]
    prefixes = [str(install), *os.environ.get('AMENT_PREFIX_PATH', str(venv)).split(os.pathsep)]
    return dict(os.environ, PATH=path, PYTHONPATH=os.pathsep.join(pythonpath),
                AMENT_PREFIX_PATH=os.pathsep.join(prefixes))


def ros2(env, *args, timeout=60):
    out = subprocess.run(['ros2', *map(str, args)], env=env, capture_output=True, text=True,
                         timeout=timeout, stdin=subprocess.DEVNULL)
    return out.returncode, out.stdout + out.stderr


def ros2_param(env, deadline, verb, *args):
    """`ros2 param VERB ARGS`, again while the node is not yet discovered (daemon-less
    discovery can miss it within the spin time) until `deadline`."""
    while True:
        code, text = ros2(env, 'param', verb, *args, *NO_DAEMON)
        if 'Node not found' not in text or time.monotonic() > deadline:
            return code, text


def start_ros2(env, log_path, *args):
    """`ros2 ARGS` in a session of its own (a Ctrl-C goes to its group only), with
    SIGINT at its default: a process started from a background shell inherits
    it ignored, and `ros2 launch` would never stop on it."""
    with open(log_path, 'wb') as log:     # the child keeps its own copy
        return subprocess.Popen(['ros2', *map(str, args)], env=env, stdout=log,
                                stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True,
                                preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def descendants(pid):
    """The PIDs of every process below `pid` (from /proc)."""
    parents = {}
    for stat in Path('/proc').glob('[0-9]*/stat'):
        try:
            fields = stat.read_text().rsplit(')', 1)[1].split()
        except (OSError, IndexError):
            continue
        parents.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    out, todo = [], [pid]
    while todo:
        kids = parents.get(todo.pop(), [])
        out += kids
        todo += kids
    return out


def ctrl_c(proc, timeout=20.0):
    """SIGINT to the process group, as a terminal's Ctrl-C; (exit status, the
    PIDs of its descendants still running once it has exited)."""
    tree = descendants(proc.pid)
    os.killpg(proc.pid, signal.SIGINT)
    try:
        code = proc.wait(timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(5)
        code = f'still running {timeout} s after SIGINT (killed)'
    deadline = time.monotonic() + 5.0
    while any(pid_alive(pid) for pid in tree) and time.monotonic() < deadline:
        time.sleep(0.1)
    left = [pid for pid in tree if pid_alive(pid)]
    for pid in left:
        os.kill(pid, signal.SIGKILL)
    return code, tree, left


def spin_until(probe, condition, timeout, what, proc, log_path):
    deadline = time.monotonic() + timeout
    while not condition():
        assert proc.poll() is None, f'it exited ({proc.returncode}) before {what}:\n' \
                                    f'{log_path.read_text(errors="replace")[-3000:]}'
        assert time.monotonic() < deadline, f'no {what} within {timeout} s:\n' \
                                            f'{log_path.read_text(errors="replace")[-3000:]}'
        probe.spin_for(0.2)


def straight_goal(odom, length_m=0.6):
    """A FollowPath goal in YAML: an untimed straight path ahead of the robot's pose."""
    pose = odom.pose.pose
    q = pose.orientation
    yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
    points = [(pose.position.x + d * math.cos(yaw), pose.position.y + d * math.sin(yaw))
              for d in (0.0, length_m / 2, length_m)]
    poses = ', '.join(f'{{pose: {{position: {{x: {x:.4f}, y: {y:.4f}}}, '
                      f'orientation: {{z: {math.sin(yaw / 2):.6f}, w: {math.cos(yaw / 2):.6f}}}}}}}'
                      for x, y in points)
    return f'{{path: {{header: {{frame_id: odom}}, poses: [{poses}]}}}}', points[-1]


def test_ros2_launch_drives_and_ros2_action_follows_a_path_and_ctrl_c_ends_all(
        ros2_env, probe, tmp_path):
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    log_path = tmp_path / 'launch.log'
    # The latest only: the probe does not spin while a ros2 command runs, and a
    # deep queue would hand it odometry seconds old.
    odom = probe.subscribe(Odometry, 'odom', QoSProfile(depth=1,
                                                        reliability=ReliabilityPolicy.BEST_EFFORT))
    launch = start_ros2(ros2_env, log_path, 'launch', 'hfuzzy_nav', 'sim.launch.py')
    try:
        names = {f'/{entry.name}' for entry in NODES if entry.name in
                 ('diff_drive_sim', 'odometry', 'velocity_controller', 'fuzzy_steering',
                  'path_publisher')}
        listed = set()
        deadline = time.monotonic() + 30.0
        while not names <= listed and time.monotonic() < deadline:
            _, text = ros2(ros2_env, 'node', 'list', *NO_DAEMON)
            listed = set(text.split())
        assert names <= listed, f'ros2 node list: {sorted(listed)}, not {sorted(names)}'
        spin_until(probe, lambda: odom, 20.0, 'odom', launch, log_path)
        x0 = odom[-1].pose.pose.position.x
        spin_until(probe, lambda: abs(odom[-1].pose.pose.position.x - x0) > 0.1, 20.0,
                   'odom moving 0.1 m', launch, log_path)
        # The goal starts from rest, once the scenario's own path (13.3 s) is done.
        spin_until(probe, lambda: 'reference path done' in log_path.read_text(errors='replace'),
                   40.0, "the end of the scenario's path", launch, log_path)
        goal, end = straight_goal(odom[-1])
        code, text = ros2(ros2_env, 'action', 'send_goal', '/follow_path',
                          'nav2_msgs/action/FollowPath', goal, timeout=90)
        assert code == 0 and 'Goal finished with status: SUCCEEDED' in text, text
        probe.spin_for(0.5)
        last = odom[-1].pose.pose.position
        assert math.hypot(last.x - end[0], last.y - end[1]) < 0.15, (last, end)
    finally:
        code, tree, left = ctrl_c(launch)
    log = log_path.read_text(errors='replace')
    assert code == 0 and not left, f'exit {code}, still running: {left}\n{log[-3000:]}'
    assert len(tree) >= len(names), tree
    assert log.count('process has finished cleanly') == len(names), log[-3000:]
    assert 'Traceback' not in log, log[-3000:]


def test_ros2_run_starts_a_node_with_the_params_file_and_ros2_param_checks_it(
        ros2_env, workspace, tmp_path):
    params = workspace / 'install' / 'hfuzzy_nav' / 'share' / 'hfuzzy_nav' / 'config' \
        / 'hfuzzy_nav.params.yaml'
    log_path = tmp_path / 'run.log'
    node = '/ros2_run/odometry'
    run = start_ros2(ros2_env, log_path, 'run', 'hfuzzy_nav', 'odometry', '--ros-args',
                     '--params-file', params, '-r', '__ns:=/ros2_run', '-p', 'max_gap_s:=2.5')
    try:
        deadline = time.monotonic() + 30.0
        while 'active' not in log_path.read_text(errors='replace'):
            assert run.poll() is None and time.monotonic() < deadline, log_path.read_text()
            time.sleep(0.1)
        code, text = ros2_param(ros2_env, deadline, 'get', node, 'max_gap_s')
        assert code == 0 and 'Double value is: 2.5' in text, text + log_path.read_text()
        code, text = ros2_param(ros2_env, deadline, 'set', node, 'max_gap_s', '100.0')
        assert 'Setting parameter failed' in text and '60' in text, text
    finally:
        code, _, left = ctrl_c(run)
    assert code == 0 and not left, f'exit {code}, left {left}: {log_path.read_text()[-2000:]}'
