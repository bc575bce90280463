"""Bags survive damage: 100 random bit flips and truncations of a recorded
MCAP file never give a traceback, never yield a damaged message as good, and
`bag repair` keeps every chunk the damage did not touch."""
import random
import shutil

import pytest

from hfuzzy_nav.bags.bag import BagError, BagReader, repair
from hfuzzy_nav.bags.bag_scan import scan
from test_bag_format import write_bag

TRIALS = 100


@pytest.fixture(scope='module')
def original(tmp_path_factory):
    bag = tmp_path_factory.mktemp('fuzz') / 'orig'
    write_bag(bag, n=3000)
    data = (bag / 'orig_0.mcap').read_bytes()
    found = scan(data)
    assert len(found.chunks) >= 8 and not found.damaged
    messages = {(m.topic, m.log_time_ns, bytes(m.data)) for m in BagReader(bag).messages()}
    # Each chunk: its byte range and the messages in it.
    by_chunk, k = [], 0
    for i, (offset, n) in enumerate(found.chunks):
        length = int.from_bytes(data[offset + 1:offset + 9], 'little')
        end = offset + 9 + length
        by_chunk.append((offset, end, found.messages[k:k + n]))
        k += n
    topics = {cid: ch.topic for cid, ch in found.channels.items()}
    return bag, data, messages, by_chunk, topics


FOOTER_HEAD = (-8 - 29, -8 - 20)   # the footer's opcode and length: where a reader finds it


def damage(data, rng):
    """(damaged bytes, touched(start, end) telling whether a byte range was hit,
    whether the damage leaves the file without a findable footer, what was done)."""
    if rng.random() < 0.3:
        cut = rng.randrange(len(data))
        return data[:cut], (lambda start, end: end > cut), True, f'truncated at {cut}'
    out = bytearray(data)
    flipped = sorted({rng.randrange(len(data)) for _ in range(rng.randint(1, 3))})
    for i in flipped:
        out[i] ^= 1 << rng.randrange(8)
    footer = range(len(data) + FOOTER_HEAD[0], len(data) + FOOTER_HEAD[1])
    return bytes(out), (lambda start, end: any(start <= i < end for i in flipped)), \
        any(i in footer for i in flipped), f'bits flipped at {flipped}'


def test_no_damage_is_read_as_data_and_repair_keeps_every_intact_chunk(original, tmp_path):
    bag, data, good, by_chunk, topics = original
    rng = random.Random(20261213)
    seen = {'refused': 0, 'damage reported': 0, 'intact chunks kept': 0}
    for trial in range(TRIALS):
        damaged, touched, no_footer, what = damage(data, rng)
        work = tmp_path / f't{trial}'
        shutil.copytree(bag, work)
        mcap = work / 'orig_0.mcap'
        (work / 'orig_0.mcap').write_bytes(damaged)
        try:
            reader = BagReader(work)
            got = {(m.topic, m.log_time_ns, bytes(m.data)) for m in reader.messages()}
            assert got <= good, f'{what}: a damaged message was read as good'
            seen['damage reported'] += bool(reader.damaged)
        except BagError:
            # Only a file without its footer (cut, or the footer itself hit) is refused whole.
            assert no_footer, f'{what}: refused although the footer stands'
            seen['refused'] += 1
        intact = [msgs for start, end, msgs in by_chunk if not touched(start, end)]
        try:
            repair(work)
        except BagError:
            assert not intact, f'{what}: repair gave up with intact chunks left'
            continue
        kept = {(m.topic, m.log_time_ns, bytes(m.data)) for m in BagReader(work).messages()}
        assert kept <= good, f'{what}: repair kept a damaged message'
        for msgs in intact:
            for m in msgs:
                assert (topics[m.channel_id], m.log_time, bytes(m.data)) in kept, \
                    f'{what}: repair lost an intact chunk'
            seen['intact chunks kept'] += 1
        assert mcap.is_file()
    # The campaign exercised all three outcomes.
    assert all(seen.values()), seen


def test_a_damaged_record_length_does_not_skip_the_chunks_after_it(original, tmp_path):
    """A record's length is not under any CRC: a flip there must not make the
    reader step over good chunks (each chunk's length field, and each gap's)."""
    bag, data, good, by_chunk, topics = original
    for n, (start, end, _) in enumerate(by_chunk[:-1]):
        # A chunk's own length made 32 KiB or 64 KiB longer (still inside the
        # file: the walk would land on good chunks' bytes), and the next record's.
        for where, bit in ((start + 2, 0x80), (start + 3, 0x01), (end + 3, 0x01)):
            damaged = bytearray(data)
            damaged[where] ^= bit
            work = tmp_path / f'c{n}_{where}'
            shutil.copytree(bag, work)
            (work / 'orig_0.mcap').write_bytes(bytes(damaged))
            got = {(m.topic, m.log_time_ns) for m in BagReader(work).messages()}
            for s, e, msgs in by_chunk:
                if not s <= where < e:
                    assert all((topics[m.channel_id], m.log_time) in got for m in msgs), \
                        f'a flip at byte {where} lost the chunk at {s}'
