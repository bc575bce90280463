"""core/input_sources.py: a second publisher is a fault, and a dead source's
twin is never taken for it."""
from hfuzzy_nav.core.input_sources import MAX_SKIP, SourceLock


def test_one_publisher_with_losses_is_trusted():
    lock = SourceLock('joint_states')
    lock.publishers(1)
    assert all(lock.arrived(s) for s in (1, 2, 3, 10, 10 + MAX_SKIP))
    assert lock.fault is None


def test_a_second_publisher_is_a_fault_while_it_publishes():
    lock = SourceLock('joint_states')
    lock.publishers(1)
    assert lock.arrived(500)
    lock.publishers(2)
    assert lock.fault == '2 publishers on joint_states'
    assert not lock.arrived(501)                 # nothing is acted on during the fault
    assert not lock.arrived(7)                   # the twin's numbers
    lock.publishers(1)                           # the twin is gone, the source goes on
    assert lock.arrived(502) and lock.fault is None


def test_the_twin_of_a_dead_source_stays_refused_until_reset():
    lock = SourceLock('joint_states')
    lock.publishers(1)
    for s in range(1, 50):
        lock.arrived(s)
    lock.publishers(2)                 # a twin republishing the last angles
    lock.arrived(3000)
    lock.publishers(1)                 # the driver died; the twin goes on
    assert not lock.arrived(3001) and not lock.arrived(3002)
    assert 'did not come from the source locked on' in lock.fault
    lock.reset()
    assert lock.arrived(3003) and lock.fault is None


def test_a_restarted_source_is_followed_when_no_second_one_was_seen():
    lock = SourceLock('joint_states')
    lock.publishers(1)
    assert lock.arrived(900) and lock.arrived(901)
    assert lock.arrived(1) and lock.relocks == 1   # numbers start again: a restart
    assert lock.arrived(2) and lock.fault is None


def test_a_second_source_before_the_count_shows_it_stops_the_input():
    """The count is sampled (10 Hz): a flood's first message is taken for a
    restart, but the old numbers going on are a second source: refused from
    then on, and after the flood has gone, until reset."""
    lock = SourceLock('cmd_vel')
    lock.publishers(1)
    assert lock.arrived(300)
    assert lock.arrived(1) and lock.relocks == 1      # one message: a restart, as far as known
    assert not lock.arrived(301) and lock.seen_several
    assert not lock.arrived(2) and not lock.arrived(302)
    lock.publishers(2)
    lock.publishers(1)
    assert not lock.arrived(303) and 'did not come from the source locked on' in lock.fault
    lock.reset()
    assert lock.arrived(304) and lock.fault is None


def test_a_restart_long_past_is_not_taken_for_a_second_source():
    lock = SourceLock('joint_states')
    lock.publishers(1)
    assert lock.arrived(1000)
    # restarted, and ran on past its old numbers: its own, not the old source's
    assert all(lock.arrived(s) for s in range(1, 1100))
    assert lock.arrived(1) and lock.relocks == 2 and not lock.seen_several


def test_several_publishers_when_allowed_and_no_sequence_numbers():
    shared = SourceLock('reference_path', allow_several=True)
    shared.publishers(3)
    assert shared.fault is None and shared.arrived(1) and shared.arrived(1)
    plain = SourceLock('cmd_vel')
    plain.publishers(1)
    assert plain.arrived(None) and plain.arrived(0)
    plain.publishers(2)
    assert not plain.arrived(0)
