"""Helpers for tests over DDS: isolation, node processes stopped by PID, and
an in-test rclpy node to publish, subscribe and set parameters."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from hfuzzy_nav.launching.launcher import pid_alive  # noqa: F401 - the tests' one too

ROOT = Path(__file__).resolve().parent.parent


def run_domain():
    """1 + pid % 200; under pytest-xdist, the workers of one run (children of
    one process) get consecutive domains, so no two of them can share one."""
    worker = os.environ.get('PYTEST_XDIST_WORKER', '')
    if worker.startswith('gw') and worker[2:].isdigit():
        return 1 + (os.getppid() * 8 + int(worker[2:]) % 8) % 200
    return 1 + os.getpid() % 200


def isolate_dds():
    """A ROS domain of this test run's own and localhost-only discovery."""
    os.environ['ROS_DOMAIN_ID'] = str(os.environ.get('HFUZZY_TEST_DOMAIN_ID') or run_domain())
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.pop('ROS_LOCALHOST_ONLY', None)
    return int(os.environ['ROS_DOMAIN_ID'])


class NodeProc:
    """A node under test in its own process; `stop()` ends it by its PID."""

    def __init__(self, module, *ros_args, log_dir=None, params_files=()):
        # a module to run with -m, or a script file (a test's stand-in node)
        cmd = [sys.executable, *([module] if module.endswith('.py') else ['-m', module]), '--ros-args']
        for f in params_files:
            cmd += ['--params-file', str(f)]
        cmd += list(ros_args)
        self.log_path = Path(log_dir or '/tmp') / f'{module.rsplit(".", 1)[-1]}-{time.time_ns()}.log'
        self.log = open(self.log_path, 'wb')
        self.proc = subprocess.Popen(cmd, stdout=self.log, stderr=subprocess.STDOUT, cwd=ROOT,
                                     stdin=subprocess.DEVNULL)
        self.pid = self.proc.pid

    def output(self):
        if not self.log.closed:
            self.log.flush()
        return self.log_path.read_text(errors='replace')

    def wait(self, timeout=30):
        return self.proc.wait(timeout)

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        self.log.close()
        return self.proc.returncode


def start_cli(*args):
    """`hfuzzy-nav ARGS` in a process of its own (for commands that talk DDS)."""
    return subprocess.Popen([sys.executable, '-m', 'hfuzzy_nav.cli', *map(str, args)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def wait_cli(probe, proc, timeout=60.0):
    """Spin the probe until `proc` ends; returns its exit status (kills it on timeout)."""
    try:
        probe.spin_until(lambda: proc.poll() is not None, timeout, 'the command')
        probe.spin_for(0.3)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)
    return proc.returncode


class TestNode:
    """An rclpy node in the test process, spun on demand."""

    def __init__(self, name='test_probe'):
        import rclpy
        from rclpy.node import Node
        self.rclpy = rclpy
        self.node = Node(name)
        self.received = {}

    def subscribe(self, kind, topic, qos=None):
        """Every message of `topic`, into a list. By default reliable and 1000 deep:
        this process, held up on a loaded machine, must not drop what it checks."""
        from rclpy.qos import QoSProfile
        self.received[topic] = []
        self.node.create_subscription(kind, topic, self.received[topic].append,
                                      qos or QoSProfile(depth=1000))
        return self.received[topic]

    def publisher(self, kind, topic, qos=None):
        from hfuzzy_nav.ros.qos import CONTROL_QOS
        return self.node.create_publisher(kind, topic, qos or CONTROL_QOS)

    def spin_for(self, seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.rclpy.spin_once(self.node, timeout_sec=0.005)

    def spin_until(self, condition, timeout=20.0, what='condition'):
        end = time.monotonic() + timeout
        while not condition():
            if time.monotonic() > end:
                raise AssertionError(f'timed out waiting for {what}')
            self.rclpy.spin_once(self.node, timeout_sec=0.01)

    def matched(self, publisher, count, also=None, timeout=30.0):
        """Spin (calling `also`) until `publisher` reaches `count` subscriptions:
        discovery takes up to seconds on a loaded machine, and what is
        published before it is lost."""
        def ready():
            if also:
                also()
            return publisher.get_subscription_count() >= count
        self.spin_until(ready, timeout, f'{count} subscriptions on {publisher.topic_name}')

    def set_parameters(self, node_name, **values):
        """SetParameters on another node; returns the list of results."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter
        client = self.node.create_client(SetParameters, f'{node_name}/set_parameters')
        self.spin_until(client.service_is_ready, 20.0, f'{node_name}/set_parameters')
        req = SetParameters.Request()
        req.parameters = [Parameter(k.replace('__', '.'), value=v).to_parameter_msg()
                          for k, v in values.items()]
        future = client.call_async(req)
        self.spin_until(future.done, 10.0, 'set_parameters reply')
        self.node.destroy_client(client)
        return future.result().results

    def get_parameters(self, node_name, *names):
        """GetParameters on another node; returns {name: value}."""
        from rcl_interfaces.srv import GetParameters
        from rclpy.parameter import parameter_value_to_python
        client = self.node.create_client(GetParameters, f'{node_name}/get_parameters')
        self.spin_until(client.service_is_ready, 20.0, f'{node_name}/get_parameters')
        future = client.call_async(GetParameters.Request(names=list(names)))
        self.spin_until(future.done, 10.0, 'get_parameters reply')
        self.node.destroy_client(client)
        return {n: parameter_value_to_python(v) for n, v in zip(names, future.result().values)}

    def destroy(self):
        self.node.destroy_node()
