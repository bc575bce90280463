"""Short launches in a row all end with exit 0: a SIGINT landing inside
rclpy's message take no longer fails the run (scripts/launch-soak runs 50)."""
import subprocess
import sys

from ros_harness import ROOT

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


def race(kind):
    return subprocess.run([sys.executable, '-c', RACE, kind], capture_output=True, text=True,
                          cwd=ROOT, timeout=60)


def test_the_race_after_a_stop_signal_is_a_clean_exit():
    out = race('signal')
    assert out.returncode == 0 and 'shutdown interrupted rclpy' in out.stderr, out.stderr


def test_the_same_error_without_a_stop_signal_is_not_hidden():
    out = race('none')
    assert out.returncode != 0 and 'RuntimeError' in out.stderr, out.stderr


def test_short_launches_in_a_row_all_end_cleanly(tmp_path):
    failures = []
    for k in range(RUNS):
        out = subprocess.run([sys.executable, '-m', 'hfuzzy_nav.cli', 'launch', 's_curve',
                              '--duration', '1', '--rate', '2', '--log-dir', tmp_path / f'r{k}'],
                             capture_output=True, text=True, cwd=ROOT, timeout=120)
        if out.returncode != 0:
            failures.append(out.stderr.strip().splitlines()[-1:])
    assert not failures, failures
