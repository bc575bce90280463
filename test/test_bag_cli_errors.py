"""Corrupt or truncated bags given to play, analyze or repair: one line, non-zero."""
import os
import subprocess
import sys

import pytest

from ros_harness import ROOT
from test_bag_format import write_bag


def cli(*args):
    return subprocess.run([sys.executable, '-m', 'hfuzzy_nav.cli', *map(str, args)],
                          capture_output=True, text=True, cwd=ROOT, timeout=60)


@pytest.fixture
def bags(tmp_path):
    truncated = tmp_path / 'truncated'
    write_bag(truncated, 1000)
    f = truncated / 'truncated_0.mcap'
    with open(f, 'r+b') as fh:
        fh.truncate(f.stat().st_size // 2)
    garbage = tmp_path / 'garbage'
    garbage.mkdir()
    (garbage / 'garbage_0.mcap').write_bytes(os.urandom(3000))
    (garbage / 'metadata.yaml').write_text('rosbag2_bagfile_information:\n  relative_file_paths: [garbage_0.mcap]\n')
    no_meta = tmp_path / 'no_meta'
    write_bag(no_meta)
    (no_meta / 'metadata.yaml').unlink()
    no_path = tmp_path / 'no_path'
    write_bag(no_path)  # valid, but no reference_path to analyse
    return {'truncated': truncated, 'garbage': garbage, 'no_meta': no_meta, 'no_path': no_path,
            'absent': tmp_path / 'absent'}


@pytest.mark.parametrize('command, bag, match', [
    ('play', 'truncated', 'bag repair'),
    ('play', 'garbage', 'not a readable MCAP'),
    ('play', 'absent', 'no such bag'),
    ('analyze', 'truncated', 'bag repair'),
    ('analyze', 'no_meta', 'no metadata.yaml'),
    ('analyze', 'no_path', 'no followed_path or reference_path'),
    ('analyze', 'garbage', 'not a readable MCAP'),
    ('bag repair', 'garbage', 'nothing to repair'),
    ('bag repair', 'absent', 'no such bag'),
])
def test_bad_bag_gives_one_line_error(bags, command, bag, match):
    out = cli(*command.split(), bags[bag])
    assert out.returncode != 0
    assert 'Traceback' not in out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and match in lines[0], out.stderr


def test_unknown_topic_and_bad_remap_for_play(bags):
    out = cli('play', bags['no_path'], '--topics', '/nope')
    assert out.returncode != 0 and 'no topic /nope' in out.stderr
    out = cli('play', bags['no_path'], '--remap', 'a-b')
    assert out.returncode != 0 and 'FROM:=TO' in out.stderr


def flip_inside_a_chunk(bag):
    from hfuzzy_nav.bags.bag_scan import scan
    mcap = next(bag.glob('*.mcap'))
    data = bytearray(mcap.read_bytes())
    offset, _ = scan(bytes(data)).chunks[1]
    data[offset + 200] ^= 0x10
    mcap.write_bytes(bytes(data))
    return offset


def test_a_damaged_chunk_is_skipped_with_its_offset_or_refused_with_strict(tmp_path):
    bag = tmp_path / 'flipped'
    write_bag(bag, 2000)
    offset = flip_inside_a_chunk(bag)
    info = cli('bag', 'info', bag)
    assert info.returncode == 0 and 'Traceback' not in info.stderr
    assert f'damaged at byte {offset}' in info.stderr and 'skipped' in info.stderr
    strict = cli('play', bag, '--strict', '--delay', '0')
    lines = strict.stderr.strip().splitlines()
    assert strict.returncode == 2 and len(lines) == 1 and f'damaged at byte {offset}' in lines[0]


def test_a_binary_metadata_file_is_one_line(tmp_path):
    bag = tmp_path / 'binary'
    write_bag(bag)
    (bag / 'metadata.yaml').write_bytes(os.urandom(300) + b'\xff\xfe')
    out = cli('analyze', bag)
    lines = out.stderr.strip().splitlines()
    assert out.returncode == 2 and len(lines) == 1 and 'not a rosbag2 metadata file' in lines[0]
