"""The launcher says when the graph could not keep up."""
from hfuzzy_nav.launching.launcher import overload_warnings


def test_overload_is_reported_when_the_graph_falls_behind():
    assert overload_warnings(0.99, 1.0, {'latency_p99_ms': 3.0}, 0.01) == []
    slow = overload_warnings(1.5, 2.0, {'latency_p99_ms': 7.0}, 0.01)
    assert len(slow) == 2 and 'fell behind' in slow[0] and 'p99 7.0 ms' in slow[1]
