"""What every hfuzzy_nav node process shares: a base class, dropping
non-finite inputs, and a main() that starts, spins and stops cleanly."""
import math
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from hfuzzy_nav.ros.parameters import StartupError, declare, refuse_unknown_overrides


class HfuzzyNode(Node):
    """A node of this package, described by `entry` (a ros.graph.NodeEntry):
    its name, and its own parameters, declared here into `self.p`."""

    entry = None

    def __init__(self):
        super().__init__(self.entry.name)
        self.p = declare(self, self.entry.schema)

    def on_shutdown(self):
        """Called once after spinning stops (finalise files, print summaries)."""


def message_class(msgtype):
    """The rclpy message class of 'pkg/msg/Name'."""
    pkg, kind, name = msgtype.split('/')
    module = __import__(f'{pkg}.{kind}', fromlist=[name])
    return getattr(module, name)


def finite(*values):
    return all(math.isfinite(v) for v in values)


def warn_dropped(node, what):
    node.get_logger().warning(f'dropped {what}: NaN or infinite value', throttle_duration_sec=1.0)


def run(node_class, args=None):
    """Create the node, spin until Ctrl-C or SIGTERM, shut down cleanly.

    Once the node has declared everything, a parameter it was given that no
    node declares stops it. A StartupError prints one line and exits with
    status 2.
    """
    rclpy.init(args=args)
    node = None
    code = 0
    try:
        node = node_class()
        refuse_unknown_overrides(node)
        rclpy.spin(node)
    except StartupError as exc:
        print(f'[{node_class.entry.name}] error: {exc}', file=sys.stderr)
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:
        # A SIGINT that lands while rclpy converts a message surfaces as a
        # RuntimeError from pybind11 after the signal handler shut the context down.
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            node.on_shutdown()
            node.destroy_node()
        if rclpy.ok():
            rclpy.try_shutdown()
    return code
