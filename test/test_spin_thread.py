"""ros/spin_thread.py: a spin thread stopped by joining it, not by rclpy's
Executor.shutdown (which does not wait for the spin)."""
import threading
import time

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from std_msgs.msg import String

from hfuzzy_nav.ros.spin_thread import SpinThread


@pytest.fixture
def context():
    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    rclpy.try_shutdown(context=context)


def slow_callback_node(context, seconds):
    """(node, executor, started, finished): a timer whose first call takes `seconds`."""
    started, finished = threading.Event(), threading.Event()
    node = rclpy.create_node('slow', context=context)

    def slow():
        if not started.is_set():
            started.set()
            time.sleep(seconds)
            finished.set()
    node.create_timer(0.01, slow)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    return node, executor, started, finished


def test_rclpys_shutdown_returns_while_a_callback_still_runs(context):
    """The premise: if this fails, rclpy's shutdown waits and SpinThread could go."""
    node, executor, started, finished = slow_callback_node(context, 0.5)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    assert started.wait(10.0)
    assert executor.shutdown(timeout_sec=2.0)
    assert not finished.is_set()
    thread.join(5.0)
    node.destroy_node()


def test_stop_waits_for_the_callback_in_progress(context):
    node, executor, started, finished = slow_callback_node(context, 0.3)
    spinner = SpinThread(executor)
    assert started.wait(10.0)
    assert spinner.stop()
    assert finished.is_set() and not spinner.thread.is_alive()
    spinner.check()
    node.destroy_node()


def test_stop_gives_up_on_a_callback_that_does_not_end(context):
    node, executor, started, finished = slow_callback_node(context, 1.0)
    spinner = SpinThread(executor)
    assert started.wait(10.0)
    assert not spinner.stop(timeout_s=0.1)
    spinner.thread.join(5.0)
    assert finished.is_set()
    assert spinner.stop()
    node.destroy_node()


def test_a_busy_node_stops_cleanly_every_time(monkeypatch):
    """Start and stop a spin with a 1 kHz timer publishing to a subscription of
    its own, 30 times, each with a fresh context: no thread dies, and
    after stop() the node and context go down with nothing left running."""
    deaths = []
    monkeypatch.setattr(threading, 'excepthook', deaths.append)
    received = 0
    for _ in range(30):
        context = rclpy.Context()
        rclpy.init(context=context)
        node = rclpy.create_node('busy', context=context)
        pub = node.create_publisher(String, 'chatter', 10)

        def on_msg(_msg):
            nonlocal received
            received += 1
        node.create_subscription(String, 'chatter', on_msg, 10)
        node.create_timer(0.001, lambda: pub.publish(String(data='x')))
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        spinner = SpinThread(executor)
        time.sleep(0.02)
        assert spinner.stop()
        spinner.check()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    assert deaths == [] and received > 0


def test_an_exception_in_the_spin_is_kept_and_raised_by_check(context):
    node = rclpy.create_node('faulty', context=context)

    def fail():
        raise ValueError('bad tick')
    node.create_timer(0.01, fail)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    spinner = SpinThread(executor)
    spinner.thread.join(10.0)
    assert not spinner.thread.is_alive()
    with pytest.raises(RuntimeError, match='spin thread died: ValueError: bad tick'):
        spinner.check()
    assert spinner.stop()
    node.destroy_node()
