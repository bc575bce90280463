"""A raw subscription whose messages are taken on a thread of their own with
the GIL released, so that a huge message never stalls the node's timers.

rclpy takes a serialized message and copies it into Python bytes with the
GIL held: for a 72 MB path that is 0.14 s measured here, in which no other
callback of the process runs. Here a thread calls rcl_take_serialized_message
through ctypes (which releases the GIL), looks at the message's first bytes
and its length only, and hands the executor either the whole bytes (admitted)
or just that head (refused, never copied). The executor never takes the
subscription itself: it is in a callback group that never executes.

The subscription may live in a DDS participant of its own (SideParticipant):
the participant that receives a message also reassembles it, and 72 MB
arriving in the node's own participant held up its other subscriptions: a
100 Hz stream's longest gap was 0.08-0.09 s, against 0.013-0.017 s with the
path in a side participant (test_raw_take.py, and in separate processes,
three of each, interleaved).

Where the rcl libraries cannot be reached through ctypes, it is an ordinary
raw subscription with the same callback (`gil_free` says which).
"""
import collections
import ctypes
import functools
import os
import threading

import rclpy
from rclpy.callback_groups import CallbackGroup
from rclpy.parameter import Parameter

HEAD_BYTES = 4096      # what `admit` sees of each message
POLL_S = 0.005         # between takes when nothing came: a message waits at most this
KEEP_BUFFER_BYTES = 1 << 20   # a larger take buffer is given back once used
TAKER_NICE = 10       # the taker thread's niceness (Linux: per thread)
RCL_RET_OK = 0
RCL_RET_SUBSCRIPTION_TAKE_FAILED = 401


class _Allocator(ctypes.Structure):       # rcutils_allocator_t
    _fields_ = [('allocate', ctypes.c_void_p), ('deallocate', ctypes.c_void_p),
                ('reallocate', ctypes.c_void_p), ('zero_allocate', ctypes.c_void_p),
                ('state', ctypes.c_void_p)]


class _Uint8Array(ctypes.Structure):      # rcutils_uint8_array_t = rcl_serialized_message_t
    _fields_ = [('buffer', ctypes.POINTER(ctypes.c_uint8)), ('buffer_length', ctypes.c_size_t),
                ('buffer_capacity', ctypes.c_size_t), ('allocator', _Allocator)]


@functools.lru_cache(maxsize=1)
def _libraries():
    """(rcl, rcutils) with the three functions typed; rclpy has loaded both.
    Once per process (an OSError is not cached: each caller falls back)."""
    rcl, rcutils = ctypes.CDLL('librcl.so'), ctypes.CDLL('librcutils.so')
    rcutils.rcutils_get_default_allocator.restype = _Allocator
    rcutils.rcutils_uint8_array_init.argtypes = [ctypes.POINTER(_Uint8Array), ctypes.c_size_t,
                                                 ctypes.POINTER(_Allocator)]
    rcutils.rcutils_uint8_array_fini.argtypes = [ctypes.POINTER(_Uint8Array)]
    rcl.rcl_take_serialized_message.argtypes = [ctypes.c_void_p, ctypes.POINTER(_Uint8Array),
                                                ctypes.c_void_p, ctypes.c_void_p]
    rcl.rcl_take_serialized_message.restype = ctypes.c_int
    return rcl, rcutils


class _NeverExecuted(CallbackGroup):
    """The executor leaves this group's entities alone: the taker thread takes them."""

    def can_execute(self, entity):
        return False

    def beginning_execution(self, entity):
        return False

    def ending_execution(self, entity):
        pass


def gil_free_available():
    try:
        _libraries()
    except (OSError, AttributeError):
        return False
    return True


class SideParticipant:
    """A node `<node's name>_<suffix>` in the node's namespace, in a context
    (so a DDS participant) of its own, for subscriptions that only a taker
    thread takes: nothing spins it, so it offers no services (no parameter
    or type-description services), no /rosout and no clock. Its topics are
    given fully resolved, by the node they serve."""

    def __init__(self, node, suffix):
        self.context = rclpy.Context()
        self.context.init(args=[])          # not the process's --ros-args: no remap applies twice
        self.node = rclpy.create_node(f'{node.get_name()}_{suffix}', namespace=node.get_namespace(),
                                      context=self.context, use_global_arguments=False,
                                      enable_rosout=False, start_parameter_services=False,
                                      parameter_overrides=[Parameter(
                                          'start_type_description_service', value=False)])

    def close(self):
        """After every RawTake on it has stopped."""
        self.node.destroy_node()
        self.context.try_shutdown()


class RawTake:
    """Subscribe raw to `topic`; `admit(head, length)` (on the taker thread: it
    must be quick and touch nothing the executor changes) decides from the
    first HEAD_BYTES and the length; then `callback(raw, head, length)` runs on
    the executor, `raw` the whole bytes if admitted and None if not. With
    `side` (a SideParticipant) the subscription is the side node's, on the
    name `topic` resolves to for `node`."""

    def __init__(self, node, msg_type, topic, qos, callback, admit, side=None,
                 **subscription_kwargs):
        self.callback, self.admit = callback, admit
        try:
            self.rcl, self.rcutils = _libraries()
        except (OSError, AttributeError):
            self.rcl = None
        self.gil_free = self.rcl is not None
        self.subscriber = node if side is None or not self.gil_free else side.node
        if not self.gil_free:
            self.subscription = node.create_subscription(
                msg_type, topic, self._on_executor_take, qos, raw=True, **subscription_kwargs)
            return
        self.subscription = self.subscriber.create_subscription(
            msg_type, node.resolve_topic_name(topic), lambda _raw: None, qos, raw=True,
            callback_group=_NeverExecuted(),
            **subscription_kwargs)
        self.taken = collections.deque()
        self.wake = node.create_guard_condition(self._deliver)
        self.stopping = threading.Event()
        self.thread = threading.Thread(target=self._take_loop, name=f'take {topic}', daemon=True)
        self.thread.start()

    def stop(self):
        """End the taker thread and unsubscribe (before the node is destroyed)."""
        if self.gil_free and self.thread.is_alive():
            self.stopping.set()
            self.thread.join(5.0)
        if self.subscription is not None:
            self.subscriber.destroy_subscription(self.subscription)
            self.subscription = None

    def _admits(self, head, length):
        try:
            return self.admit(head, length)
        except Exception:  # noqa: BLE001 - the callback says why, from the head
            return False

    def _on_executor_take(self, raw):
        head = raw[:HEAD_BYTES]
        self.callback(raw if self._admits(head, len(raw)) else None, head, len(raw))

    def _deliver(self):
        while self.taken:
            self.callback(*self.taken.popleft())

    def _take_loop(self):
        try:   # a huge copy yields the cores to the node's own callbacks
            os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), TAKER_NICE)
        except (OSError, AttributeError):
            pass
        alloc = self.rcutils.rcutils_get_default_allocator()
        msg = _Uint8Array()
        if self.rcutils.rcutils_uint8_array_init(ctypes.byref(msg), 0, ctypes.byref(alloc)):
            return
        try:
            while not self.stopping.is_set():
                try:
                    with self.subscription.handle:   # not destroyed while we take
                        ret = self.rcl.rcl_take_serialized_message(
                            self.subscription.handle.pointer, ctypes.byref(msg), None, None)
                except Exception:  # noqa: BLE001 - the subscription or context is gone
                    return
                if ret != RCL_RET_OK:
                    if ret != RCL_RET_SUBSCRIPTION_TAKE_FAILED:   # not just "nothing came"
                        self.rcutils.rcutils_reset_error()
                    self.stopping.wait(POLL_S)
                    continue
                length = msg.buffer_length
                head = ctypes.string_at(msg.buffer, min(length, HEAD_BYTES))
                raw = ctypes.string_at(msg.buffer, length) if self._admits(head, length) else None
                if msg.buffer_capacity > KEEP_BUFFER_BYTES:   # give the memory back
                    self.rcutils.rcutils_uint8_array_fini(ctypes.byref(msg))
                    self.rcutils.rcutils_uint8_array_init(ctypes.byref(msg), 0, ctypes.byref(alloc))
                self.taken.append((raw, head, length))
                try:
                    self.wake.trigger()
                except Exception:  # noqa: BLE001 - the node is being destroyed
                    return
        finally:
            self.rcutils.rcutils_uint8_array_fini(ctypes.byref(msg))
