"""A damage-tolerant reading of one MCAP file: its records walked in order,
every chunk's CRC checked, a damaged chunk reported with its offset and
skipped, and the walk picked up again at the next chunk that checks out.
Only messages from chunks whose CRC holds are returned, so a flipped bit is
never read as data. Schemas and channels come from the chunks, and from the
summary section when the footer's CRC vouches for it."""
import struct
import zlib
from dataclasses import dataclass, field
from io import BytesIO

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Footer, Message, Schema
from mcap.stream_reader import breakup_chunk

MAGIC = b'\x89MCAP0\r\n'
_HEAD = struct.Struct('<BQ')          # opcode, record length
_FOOTER_LENGTH = 8 + 8 + 4
_MIN_CHUNK_LENGTH = 8 + 8 + 8 + 4 + 4 + 8
_OPCODES = {int(op) for op in Opcode}


@dataclass
class Scan:
    schemas: dict = field(default_factory=dict)     # id -> Schema
    channels: dict = field(default_factory=dict)    # id -> Channel
    messages: list = field(default_factory=list)    # Message records, file order
    chunks: list = field(default_factory=list)      # (offset, message count) of good chunks
    damaged: list = field(default_factory=list)     # (offset, reason): data lost
    notes: list = field(default_factory=list)       # (offset, what): nothing lost, but unchecked
    has_magic: bool = False
    has_footer: bool = False

    @property
    def readable(self):
        """Whether anything of an MCAP file was found at all."""
        return self.has_magic or bool(self.chunks) or self.has_footer


def scan(data):
    """Scan the bytes of an MCAP file."""
    out = Scan(has_magic=data[:len(MAGIC)] == MAGIC)
    footer = len(data) - len(MAGIC) - _HEAD.size - _FOOTER_LENGTH   # where a footer stands
    end = len(data)
    if footer >= len(MAGIC) and _HEAD.unpack_from(data, footer) == (Opcode.FOOTER, _FOOTER_LENGTH):
        out.has_footer, end = True, footer
        _summary(data, footer, out)
    pos = len(MAGIC) if out.has_magic else 0
    if not out.has_magic:
        out.damaged.append((0, 'no MCAP magic at the start'))
        pos = _next_chunk(data, 0, end)
    # Only chunks carry a CRC: the walk trusts a record's length only up to the
    # next chunk that checks out. `last` is the end of the last good chunk; a
    # damaged length field that skipped chunks is caught by looking for chunks
    # between `last` and wherever the walk lands.
    last = pos or 0
    unchecked = 0
    while True:
        if pos is None or pos + _HEAD.size > end:
            pos = _next_chunk(data, last, end)     # chunks the walk stepped over at the end
            if pos is None:
                break
            out.damaged.append((last, 'misframed records: resumed at the next good chunk'))
            continue
        op, length = _HEAD.unpack_from(data, pos)
        body_start, body_end = pos + _HEAD.size, pos + _HEAD.size + length
        if op not in _OPCODES or body_end > end:
            out.damaged.append((pos, 'unreadable record header' if body_end <= end
                                else 'record runs past the end of the file (cut short?)'))
            pos = _next_chunk(data, last, end)
            continue
        body = data[body_start:body_end]
        if op == Opcode.CHUNK:
            records, reason = _chunk_records(body)
            if records is None:
                out.damaged.append((pos, reason))
                # From `last`: a misframed walk may have stepped over good chunks to get here.
                pos = _next_chunk(data, last, end)
                continue
            missed = _next_chunk(data, last, pos) if pos > last else None
            if missed is not None:
                out.damaged.append((last, 'misframed records: resumed at the next good chunk'))
                pos = missed
                continue
            if reason:
                out.notes.append((pos, reason))
            n = 0
            for record in records:
                if isinstance(record, Message):
                    out.messages.append(record)
                    n += 1
                else:
                    _keep(out, record)
            out.chunks.append((pos, n))
            last = body_end
        elif op in (Opcode.SCHEMA, Opcode.CHANNEL, Opcode.MESSAGE):
            # Outside chunks (files written without chunking): nothing to check them by.
            try:
                stream = ReadDataStream(BytesIO(body))
                if op == Opcode.MESSAGE:
                    out.messages.append(Message.read(stream, length))
                    unchecked += 1
                else:
                    _keep(out, (Schema if op == Opcode.SCHEMA else Channel).read(stream))
            except Exception:  # noqa: BLE001 - a damaged record: skip to the next chunk
                out.damaged.append((pos, 'damaged record outside chunks'))
                pos = _next_chunk(data, last, end)
                continue
        elif op == Opcode.DATA_END:
            pos = None      # the summary section follows: read through the footer's CRC, if at all
            end = body_start
            continue
        pos = body_end
    if unchecked:
        out.notes.append((0, f'{unchecked} messages outside chunks: no CRC to check them by'))
    return out


MAX_CHUNK_BYTES = 256 * 1024 * 1024   # a chunk header asking for more is damage, not data


def _chunk_records(body):
    """(records, note or None) of a chunk whose CRC holds (a chunk written without a
    CRC is taken, with a note), or (None, reason). The chunk must fill the record
    exactly: its outer length is not under the CRC, so a chunk that parses in a
    longer record means that length was damaged (and would skip what follows)."""
    if len(body) < _MIN_CHUNK_LENGTH:
        return None, 'chunk too short'
    try:
        chunk = Chunk.read(ReadDataStream(BytesIO(body)))
        if _MIN_CHUNK_LENGTH + len(chunk.compression.encode()) + len(chunk.data) != len(body):
            return None, 'chunk does not fill its record (record length damaged)'
        if chunk.uncompressed_size > MAX_CHUNK_BYTES:
            return None, f'chunk claims {chunk.uncompressed_size} bytes uncompressed'
        records = breakup_chunk(chunk, validate_crc=True)
        return records, ('chunk written without a CRC: not checked'
                         if chunk.uncompressed_crc == 0 else None)
    except Exception as exc:  # noqa: BLE001 - zstd, lz4, struct and CRC errors alike
        return None, f'damaged chunk ({type(exc).__name__})'


def _next_chunk(data, start, end):
    """The offset of the next chunk record at or after `start` whose CRC holds, or None."""
    op = bytes([Opcode.CHUNK])
    pos = data.find(op, start, end)
    while pos != -1:
        if pos + _HEAD.size <= end:
            length = _HEAD.unpack_from(data, pos)[1]
            stop = pos + _HEAD.size + length
            if _MIN_CHUNK_LENGTH <= length and stop <= end:
                records, _ = _chunk_records(data[pos + _HEAD.size:stop])
                if records is not None:
                    return pos
        pos = data.find(op, pos + 1, end)
    return None


def _keep(out, record):
    if isinstance(record, Schema):
        out.schemas.setdefault(record.id, record)
    elif isinstance(record, Channel):
        out.channels.setdefault(record.id, record)


def _summary(data, footer_pos, out):
    """Schemas and channels of the summary section, if the footer's CRC vouches for it."""
    try:
        footer = Footer.read(ReadDataStream(BytesIO(data[footer_pos + _HEAD.size:])))
    except Exception:  # noqa: BLE001
        return
    start = footer.summary_start
    if not start or footer.summary_crc == 0 or not 0 < start < footer_pos:
        return
    covered = data[start:footer_pos + _HEAD.size + 16]   # up to the CRC field
    if zlib.crc32(covered) != footer.summary_crc:
        out.notes.append((start, 'summary section fails its CRC: not used (the data is read '
                                 'from the chunks)'))
        return
    pos = start
    while pos + _HEAD.size <= footer_pos:
        op, length = _HEAD.unpack_from(data, pos)
        body = data[pos + _HEAD.size:pos + _HEAD.size + length]
        try:
            if op == Opcode.SCHEMA:
                _keep(out, Schema.read(ReadDataStream(BytesIO(body))))
            elif op == Opcode.CHANNEL:
                _keep(out, Channel.read(ReadDataStream(BytesIO(body))))
        except Exception:  # noqa: BLE001 - the CRC held, so this is not expected
            return
        pos += _HEAD.size + length
