import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from ros_harness import TestNode, isolate_dds  # noqa: E402

isolate_dds()  # before anything initialises DDS, and inherited by every child process


@pytest.fixture(scope='session')
def ros():
    import rclpy
    rclpy.init()
    yield rclpy
    rclpy.try_shutdown()


@pytest.fixture
def probe(ros):
    node = TestNode()
    yield node
    node.destroy()


@pytest.fixture
def procs():
    """Node processes started by a test; all stopped by PID at its end."""
    started = []
    yield started
    for p in started:
        p.stop()
