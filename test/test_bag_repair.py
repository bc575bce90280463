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
    _, counts, _ = repair(bag)
    reader = BagReader(bag)  # now whole: metadata.yaml and an indexed MCAP
    assert reader.counts() == counts
    cmds = [decode(m).linear.x for m in reader.messages(['/cmd_vel'])]
    assert 900 <= len(cmds) < 2000
    assert cmds == pytest.approx([k * 0.01 for k in range(len(cmds))])  # a prefix, none lost within


def test_repair_restores_a_lost_metadata_file(tmp_path):
    bag = tmp_path / 'meta'
    write_bag(bag)
    (bag / 'metadata.yaml').unlink()
    _, counts, _ = repair(bag)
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
    _, counts, _ = repair(bag)
    got = [decode(m).linear.x for m in BagReader(bag).messages(['/chatter'])]
    assert counts['/chatter'] == len(got) > 0
    assert got == [float(k) for k in range(int(got[0]), int(got[-1]) + 1)]  # no gaps
    assert last_sent - got[-1] <= 100  # 100 Hz: at most the last second lost


def cut_bag(tmp_path, name='cut'):
    bag = tmp_path / name
    write_bag(bag, n=2000)
    mcap = bag / f'{name}_0.mcap'
    with open(mcap, 'r+b') as fh:
        fh.truncate(int(mcap.stat().st_size * 0.6))
    (bag / 'metadata.yaml').unlink()
    return bag, mcap


def test_repair_keeps_the_original_and_a_second_repair_changes_nothing(tmp_path):
    bag, mcap = cut_bag(tmp_path)
    original = mcap.read_bytes()
    _, counts, written = repair(bag)
    assert written and (bag / 'cut_0.damaged.mcap').read_bytes() == original
    files = {p.name: p.read_bytes() for p in bag.iterdir()}
    _, again, written = repair(bag)
    assert not written and again == counts
    assert {p.name: p.read_bytes() for p in bag.iterdir()} == files


def test_repair_on_a_full_filesystem_leaves_the_bag_as_it_was(tmp_path):
    """The repaired copy is written under a temporary name first: here that
    name leads to /dev/full (every write: ENOSPC), as on a full disk."""
    bag, mcap = cut_bag(tmp_path)
    original = mcap.read_bytes()
    (bag / 'cut_0.mcap.repairing').symlink_to('/dev/full')
    with pytest.raises(BagError, match=r'cannot write the repaired bag: No space left on device '
                                       r'\(the bag is as it was\); give --out DIR'):
        repair(bag)
    assert sorted(p.name for p in bag.iterdir()) == ['cut_0.mcap']
    assert mcap.read_bytes() == original


def test_repair_to_another_directory_leaves_the_bag_alone(tmp_path):
    bag, mcap = cut_bag(tmp_path)
    original = mcap.read_bytes()
    dest, counts, written = repair(bag, out=tmp_path / 'elsewhere')
    assert written and dest == tmp_path / 'elsewhere' / 'cut'
    assert BagReader(dest).counts() == counts and counts['/cmd_vel'] >= 900
    assert sorted(p.name for p in bag.iterdir()) == ['cut_0.mcap'] and mcap.read_bytes() == original
    with pytest.raises(BagError, match='already exists and is not empty'):
        repair(bag, out=tmp_path / 'elsewhere')


@pytest.fixture
def tiny_filesystem(tmp_path):
    """A 256 KiB tmpfs: a disk that fills (needs root, as CI has)."""
    import subprocess
    where = tmp_path / 'tiny'
    where.mkdir()
    if subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=256k', 'tmpfs', str(where)],
                      capture_output=True).returncode != 0:
        pytest.skip('cannot mount a tmpfs here (not root)')
    yield where
    subprocess.run(['umount', '-l', str(where)], check=False)


def test_a_full_disk_stops_the_recording_cleanly_and_repair_recovers_it_elsewhere(
        tmp_path, probe, tiny_filesystem):
    """2 KiB of random hex a message, 1000 of them: far over the 256 KiB disk."""
    from std_msgs.msg import String
    bag = tiny_filesystem / 'full'
    rec = NodeProc('hfuzzy_nav.ros.recorder', '-p', f'output:={bag}',
                   '-p', 'topics:=[chatter]', '-p', 'flush_period_s:=0.1', log_dir=tmp_path)
    pub = probe.publisher(String, 'chatter')
    try:
        probe.spin_until(lambda: pub.get_subscription_count() > 0, 30.0, 'the recorder')
        for k in range(1000):
            pub.publish(String(data=f'{k:06d} ' + os.urandom(1024).hex()))
            probe.spin_for(0.002)
        probe.spin_for(0.5)
        assert rec.proc.poll() is None, 'the recorder died'
    finally:
        code = rec.stop()
    log = rec.output()
    assert code == 0 and 'Traceback' not in log, log
    assert 'recording stopped: No space left on device' in log
    assert 'before the recording stopped (No space left on device)' in log
    assert (bag / 'full_0.mcap').stat().st_size > 0       # never emptied
    dest, counts, written = repair(bag, out=tmp_path / 'recovered')
    got = [int(decode(m).data[:6]) for m in BagReader(dest).messages(['/chatter'])]
    print(f'\nfull disk (256 KiB): {len(got)} of 1000 messages of 2 KiB kept, 0 to '
          f'{len(got) - 1} without a gap')
    assert written and len(got) > 20 and got == list(range(len(got)))
