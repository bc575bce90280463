"""A callback that raises is logged and counted; it never reaches the
executor, where it would end the spin and the node."""
import inspect

from hfuzzy_nav.ros.common import guarded


class FakeNode:
    def __init__(self):
        self.callback_errors = 0
        self.logged = []

    def get_logger(self):
        node = self

        class Logger:
            def error(self, text, throttle_duration_sec=None):
                node.logged.append(text)
        return Logger()


def test_a_raising_callback_is_logged_and_counted_not_raised():
    node = FakeNode()
    calls = []

    def bad(msg):
        calls.append(msg)
        raise ValueError('one pose')
    cb = guarded(node, bad, 'reference_path')
    assert cb('m1') is None and cb('m2') is None          # no exception escapes
    assert calls == ['m1', 'm2'] and node.callback_errors == 2
    assert 'reference_path callback failed: ValueError: one pose' in node.logged[0]


def test_a_good_callback_is_untouched():
    node = FakeNode()
    assert guarded(node, lambda m: m * 2, 'odom')(21) == 42 and node.callback_errors == 0


def test_the_signature_is_kept_so_rclpy_passes_the_message_info():
    # rclpy passes (msg, MessageInfo) only to a callback that cannot bind one
    # argument; the recorder needs the info's receipt and source stamps.
    node = FakeNode()
    seen = []
    with_info = guarded(node, lambda msg, info: seen.append((msg, info)), 'joint_states')
    sig = inspect.signature(with_info)
    assert len(sig.parameters) == 2
    try:
        sig.bind(object())
        raise AssertionError('a two-argument callback bound one argument')
    except TypeError:
        pass
    with_info('m', {'source_timestamp': 1})
    assert seen == [('m', {'source_timestamp': 1})]
    assert len(inspect.signature(guarded(node, lambda msg: None, 'odom')).parameters) == 1
