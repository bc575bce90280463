"""Crash safety: a recorder killed with SIGKILL loses at most the last second,
and `bag repair` makes a cut bag whole again."""
import os
import signal
import time

import pytest
from geometry_msgs.msg import Twist

from hfuzzy_nav.bags.bag import BagError, BagReader, decode, repair
from ros_harness import NodeProc
from test_bag_format import write_bag


def test_repair_recovers_a_bag_cut_short(tmp_path):
    bag = tmp_path / 'cut'
    write_bag(bag, n=2000)
    mcap = bag / 'cut_0.mcap'
    size = mcap.stat().st_size
    with open(mcap, 'r+b') as fh:
        fh.truncate(int(size * 0.6))  # no summary, no footer, a chunk cut in half
    (bag / 'metadata.yaml').unlink()
    with pytest.raises(BagError, match='repair'):
        BagReader(bag)
    _, counts = repair(bag)
    reader = BagReader(bag)  # now whole: metadata.yaml and an indexed MCAP
    assert reader.counts() == counts
    cmds = [decode(m).linear.x for m in reader.messages(['/cmd_vel'])]
    assert 900 <= len(cmds) < 2000
    assert cmds == pytest.approx([k * 0.01 for k in range(len(cmds))])  # a prefix, none lost within


def test_repair_restores_a_lost_metadata_file(tmp_path):
    bag = tmp_path / 'meta'
    write_bag(bag)
    (bag / 'metadata.yaml').unlink()
    _, counts = repair(bag)
    assert counts == {'/cmd_vel': 250, '/odom': 125}


def test_repair_refuses_what_is_not_mcap(tmp_path):
    bag = tmp_path / 'junk'
    bag.mkdir()
    (bag / 'junk_0.mcap').write_bytes(os.urandom(5000))
    with pytest.raises(BagError, match='nothing to repair'):
        repair(bag)
    with pytest.raises(BagError, match='no such bag'):
        repair(tmp_path / 'absent')


def test_recorder_killed_with_sigkill_loses_at_most_the_last_second(tmp_path, probe):
    bag = tmp_path / 'killed'
    rec = NodeProc('hfuzzy_nav.ros.recorder', '-p', f'output:={bag}',
                   '-p', 'topics:=[chatter]', log_dir=tmp_path)
    pub = probe.publisher(Twist, 'chatter')
    try:
        msg = Twist()
        seq = 0
        probe.spin_until(lambda: pub.get_subscription_count() > 0, 30.0, 'the recorder')
        probe.spin_for(0.3)
        end = time.monotonic() + 3.0
        while time.monotonic() < end:
            msg.linear.x = float(seq)
            pub.publish(msg)
            seq += 1
            probe.spin_for(0.01)
        rec.proc.send_signal(signal.SIGKILL)
        rec.proc.wait(10)
        last_sent = seq - 1
    finally:
        rec.stop()
    assert not (bag / 'metadata.yaml').exists()  # killed: never finalised
    _, counts = repair(bag)
    got = [decode(m).linear.x for m in BagReader(bag).messages(['/chatter'])]
    assert counts['/chatter'] == len(got) > 0
    assert got == [float(k) for k in range(int(got[0]), int(got[-1]) + 1)]  # no gaps
    assert last_sent - got[-1] <= 100  # 100 Hz: at most the last second lost
