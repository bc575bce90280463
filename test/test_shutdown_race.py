"""Short launches in a row all end with exit 0: a SIGINT landing inside
rclpy's message take no longer fails the run (scripts/launch-soak runs 50),
and a second SIGINT during the cleanup (Ctrl-C under `ros2 launch`: the
terminal's and then launch's own) does not break it. SIGUSR1 (the launcher's
last word to a node that did not stop) prints its stacks and changes nothing."""
import signal
import subprocess
import sys
import time

import pytest

from ros_harness import ROOT, NodeProc

RUNS = 2   # a smoke check: the race itself is forced deterministically below
RACE = """
import os, signal, sys, time
import rclpy
from hfuzzy_nav.ros import common
from hfuzzy_nav.ros.path_publisher import PathPublisherNode

def spin(node):
    if sys.argv[1] == 'signal':
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(0.2)
    raise RuntimeError("Unable to convert call argument '0' to Python object")

rclpy.spin = spin
sys.exit(common.run(PathPublisherNode, ['x']))
"""

TWO_SIGINTS = """
import os, signal, sys, time
import rclpy
from hfuzzy_nav.ros import common
from hfuzzy_nav.ros.path_publisher import PathPublisherNode

def spin(node):
    os.kill(os.getpid(), signal.SIGINT)    # the terminal's
    time.sleep(1.0)

def destroy_node(self, destroy=PathPublisherNode.destroy_node):
    os.kill(os.getpid(), signal.SIGINT)    # ros2 launch's, during the cleanup
    time.sleep(0.2)
    destroy(self)
    print('destroyed', flush=True)

rclpy.spin = spin
PathPublisherNode.destroy_node = destroy_node
sys.exit(common.run(PathPublisherNode, ['x']))
"""

HUNG_TEARDOWN = """
import os, signal, sys, time
import rclpy
from hfuzzy_nav.ros import common
from hfuzzy_nav.ros.path_publisher import PathPublisherNode

def spin(node):
    os.kill(os.getpid(), signal.SIGINT)

def destroy_node(self):
    time.sleep(60)          # DDS teardown that never returns

rclpy.spin = spin
PathPublisherNode.destroy_node = destroy_node
sys.exit(common.run(PathPublisherNode, ['x']))
"""


def race(kind):
    return subprocess.run([sys.executable, '-c', RACE, kind], capture_output=True, text=True,
                          cwd=ROOT, timeout=60)


def test_the_race_after_a_stop_signal_is_a_clean_exit():
    out = race('signal')
    assert out.returncode == 0 and 'shutdown interrupted rclpy' in out.stderr, out.stderr


def test_the_same_error_without_a_stop_signal_is_not_hidden():
    out = race('none')
    assert out.returncode != 0 and 'RuntimeError' in out.stderr, out.stderr


def test_a_second_sigint_during_the_cleanup_does_not_break_it():
    out = subprocess.run([sys.executable, '-c', TWO_SIGINTS], capture_output=True, text=True,
                         cwd=ROOT, timeout=60)
    assert out.returncode == 0 and 'destroyed' in out.stdout, out.stderr
    assert 'Traceback' not in out.stderr, out.stderr


@pytest.mark.parametrize('gap_s', [0.01, 0.02, 0.04])
def test_a_second_sigint_while_the_node_exits_does_not_kill_it(gap_s, tmp_path):
    # 20 ms after the first, the node is tearing DDS down, past its cleanup:
    # this killed it with SIGINT (exit -2) before its handlers stayed ignoring.
    node = NodeProc('hfuzzy_nav.ros.odometry', log_dir=tmp_path)
    try:
        deadline = time.monotonic() + 30.0
        while 'active' not in node.output():     # spinning, its handlers in place
            assert node.proc.poll() is None and time.monotonic() < deadline, node.output()
            time.sleep(0.05)
        node.proc.send_signal(signal.SIGINT)
        time.sleep(gap_s)
        node.proc.send_signal(signal.SIGINT)
        assert node.wait(15) == 0, node.output()
    finally:
        node.stop()


def test_short_launches_in_a_row_all_end_cleanly(tmp_path):
    failures = []
    for k in range(RUNS):
        # niced: this module runs beside the timed graphs (test/conftest.py), and
        # what it checks is how the runs end, not how fast they go
        out = subprocess.run(['nice', '-n', '10', sys.executable, '-m', 'hfuzzy_nav.cli',
                              'launch', 's_curve',
                              '--duration', '1', '--rate', '2', '--log-dir', tmp_path / f'r{k}'],
                             capture_output=True, text=True, cwd=ROOT, timeout=120)
        if out.returncode != 0:
            failures.append(out.stderr.strip().splitlines()[-1:])
    assert not failures, failures


def test_sigusr1_prints_every_threads_stack_and_the_node_goes_on(tmp_path):
    """What the launcher sends a node that did not stop, before SIGKILL: the
    log then says where it hung. The node keeps running and stops as usual."""
    node = NodeProc('hfuzzy_nav.ros.velocity_controller', log_dir=tmp_path)
    try:
        deadline = time.monotonic() + 30.0
        while 'active' not in node.output():
            assert node.proc.poll() is None and time.monotonic() < deadline, node.output()
            time.sleep(0.05)
        node.proc.send_signal(signal.SIGUSR1)
        while 'most recent call first' not in node.output():
            assert time.monotonic() < deadline, node.output()
            time.sleep(0.05)
        time.sleep(0.3)
        assert node.proc.poll() is None
        out = node.output()
        assert 'Current thread' in out and 'spin' in out, out
        node.proc.send_signal(signal.SIGINT)
        assert node.wait(15) == 0, node.output()
    finally:
        node.stop()


def test_a_teardown_that_hangs_ends_the_process_with_its_stacks():
    """Past its cleanup a node exits within TEARDOWN_TIMEOUT_S, with status
    TEARDOWN_HUNG_EXIT (the launcher warns) and its stacks, whatever DDS does."""
    from hfuzzy_nav.ros.common import TEARDOWN_TIMEOUT_S
    from hfuzzy_nav.ros.graph import TEARDOWN_HUNG_EXIT
    t0 = time.monotonic()
    out = subprocess.run([sys.executable, '-c', HUNG_TEARDOWN], capture_output=True, text=True,
                         cwd=ROOT, timeout=60)
    took = time.monotonic() - t0
    assert out.returncode == TEARDOWN_HUNG_EXIT, out.stderr
    assert 'tearing DDS down hung 3 s after the cleanup' in out.stderr
    assert 'in destroy_node' in out.stderr, out.stderr
    assert TEARDOWN_TIMEOUT_S <= took < TEARDOWN_TIMEOUT_S + 20.0
