"""Short launches in a row all end with exit 0: a SIGINT landing inside
rclpy's message take no longer fails the run (scripts/launch-soak runs 50)."""
import subprocess
import sys

from ros_harness import ROOT

RUNS = 4


def test_short_launches_in_a_row_all_end_cleanly(tmp_path):
    failures = []
    for k in range(RUNS):
        out = subprocess.run([sys.executable, '-m', 'hfuzzy_nav.cli', 'launch', 's_curve',
                              '--duration', '1', '--rate', '2', '--log-dir', tmp_path / f'r{k}'],
                             capture_output=True, text=True, cwd=ROOT, timeout=120)
        if out.returncode != 0:
            failures.append(out.stderr.strip().splitlines()[-1:])
    assert not failures, failures
