"""The QoS profiles of the graph's topics."""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

CONTROL_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_LAST)
# A path is a one-shot message: a late subscriber still gets the latest one.
LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL, history=HistoryPolicy.KEEP_LAST)
CLOCK_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_LAST)
# Driver streams (joint_states, odom) are subscribed best effort: that matches
# reliable publishers and the best-effort ones of real drivers alike.
SENSOR_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT,
                        durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_LAST)
# Odometry integrates every encoder reading: a second of them queued, so that a
# node held up a moment (a loaded machine) takes up what came meanwhile.
ENCODER_INTEGRATION_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT,
                                     durability=DurabilityPolicy.VOLATILE,
                                     history=HistoryPolicy.KEEP_LAST)
# A path subscribed volatile matches every publisher (a planner's, RViz's); the
# latched one also gets a transient-local publisher's last path when joining late.
PATH_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_LAST)
# What fuzzy_steering subscribes paths with: the same, but PATH_INTAKE_DEPTH
# deep, so that paths arriving together are each taken in turn (a refused one
# must not replace a good one still queued). Its memory bound: that many
# messages of the largest size a publisher sends.
PATH_INTAKE_DEPTH = 10
LATCHED_PATH_INTAKE_QOS = QoSProfile(depth=PATH_INTAKE_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                                     durability=DurabilityPolicy.TRANSIENT_LOCAL,
                                     history=HistoryPolicy.KEEP_LAST)
PATH_INTAKE_QOS = QoSProfile(depth=PATH_INTAKE_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_LAST)
# /tf as tf2_ros broadcasts it; /tf_static latched.
TF_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_LAST)
TF_STATIC_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL, history=HistoryPolicy.KEEP_LAST)
