"""The lab's uSkin serial frame: layout as data, an encoder, and a resynchronising parser.

The frame (``docs/protocols/uskin-serial.md`` is the full description)::

    byte  0    1    2      3       4   5     6     7 .. 7+6N-1               7+6N  7+6N+1
        +----+----+------+-------+---------+-----+--------------------------+-----------+
        | AA | 55 | board| sensor|  seq    |  N  | x0 y0 z0 x1 y1 z1 ...    |  CRC-16   |
        +----+----+------+-------+---------+-----+--------------------------+-----------+
                  |<------------------- covered by the CRC --------------->|
    seq: uint16 big-endian, +1 per frame of this (board, sensor), wraps at 65536
    N:   taxel count, 1..64; readings: 3N uint16 big-endian, x y z per taxel in layout order
    CRC: CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF), big-endian

Readings are the chip's unsigned 16-bit raw values, as XELA's own stack reports them
(reference/tactile.md 4.3-4.4: uint16 x, y, z per taxel; big-endian 16-bit fields in the raw CAN
frames seen in omron-sinicx/xela_ros ``xela_sensor.py``). The sync word, the header and the CRC are
this project's choice for the lab's board firmware, not a vendor format. The CRC is Python's
``binascii.crc_hqx`` (CRC-CCITT, C implementation) started at 0xFFFF, so a frame costs one C call.

The parser never raises on bad input: it counts what it drops (:class:`ParserStats`) and moves on.
This module imports nothing from handsdk but the errors.
"""

from __future__ import annotations

import binascii
import struct
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from handsdk.interfaces.errors import ProtocolError

SYNC = b"\xaa\x55"
HEADER = struct.Struct(">2sBBHB")  # sync, board, sensor, seq, n_taxels
CRC = struct.Struct(">H")
HEADER_SIZE = HEADER.size  # 7
CRC_SIZE = CRC.size  # 2
MAX_TAXELS = 64
CRC_INIT = 0xFFFF
SEQUENCE_MODULO = 1 << 16
REORDER_WINDOW = 1024  # frames; a number this far behind the newest is late, further is a wrap
_READING = np.dtype(">u2")  # one reading: uint16 big-endian
_FAST_PATH_BYTES = 8 * 153  # reads up to this size try the whole-frames path first
# bound once: the whole-frames path runs per frame, at thousands of frames a second
_unpack_header = HEADER.unpack_from
_crc = binascii.crc_hqx
_new_tuple = tuple.__new__


def frame_size(n_taxels: int) -> int:
    """Bytes in a frame of ``n_taxels`` taxels."""
    return HEADER_SIZE + 6 * n_taxels + CRC_SIZE


def crc16(data: bytes | memoryview) -> int:
    """CRC-16/CCITT-FALSE of ``data`` (check value of b"123456789" is 0x29B1)."""
    return binascii.crc_hqx(data, CRC_INIT)


class UskinFrame(NamedTuple):
    """One accepted (CRC-checked) frame; its readings are decoded when :attr:`counts` is read.

    A board streams a frame per sensor per millisecond and the driver serves the newest one at
    the control rate, so most frames are never looked at: decoding on access keeps the parser's
    per-frame cost to the header and the CRC.

    Attributes:
        board: board id (0..255).
        sensor: sensor id on that board (0..255).
        sequence: 0..65535.
        raw: immutable bytes holding the frame.
        offset: where the frame starts in ``raw``.
    """

    board: int
    sensor: int
    sequence: int
    raw: bytes
    offset: int

    @property
    def n_taxels(self) -> int:
        return self.raw[self.offset + 6]

    @property
    def counts(self) -> npt.NDArray[np.uint16]:
        """(n_taxels, 3) uint16, x y z per taxel: a read-only view of ``raw``, no copy."""
        return np.ndarray((self.raw[self.offset + 6], 3), _READING, self.raw, self.offset + HEADER_SIZE)


def encode_frame(board: int, sensor: int, sequence: int, counts: npt.ArrayLike) -> bytes:
    """Pack one frame. ``counts`` (n_taxels, 3) is rounded and clipped to 0..65535."""
    arr = np.clip(np.rint(np.asarray(counts, dtype=np.float64)), 0, 65535).astype(">u2")
    if arr.ndim != 2 or arr.shape[1] != 3 or not 1 <= arr.shape[0] <= MAX_TAXELS:
        raise ProtocolError(f"a uSkin frame holds (1..{MAX_TAXELS}, 3) counts, not {arr.shape}")
    body = HEADER.pack(SYNC, board, sensor, sequence % SEQUENCE_MODULO, arr.shape[0]) + arr.tobytes()
    return body + CRC.pack(crc16(memoryview(body)[2:]))


@dataclass
class ParserStats:
    """What the parser accepted and dropped since it was made.

    Attributes:
        frames: frames accepted.
        bad_checksum: frames whose CRC did not match.
        truncated: frames cut short (another sync word inside the claimed body, or the stream
            ended mid-frame: see :meth:`UskinParser.reset`).
        bad_header: sync words followed by an impossible or unexpected taxel count.
        garbage_bytes: bytes skipped while looking for a sync word.
        gaps: frames missing according to sequence numbers (sum of the jumps).
        duplicates: valid frames dropped because their sequence number repeated the newest.
        late: valid frames dropped because their sequence number was behind the newest (by at
            most :data:`REORDER_WINDOW`; further behind is a wrap after lost frames).
    """

    frames: int = 0
    bad_checksum: int = 0
    truncated: int = 0
    bad_header: int = 0
    garbage_bytes: int = 0
    gaps: int = 0
    duplicates: int = 0
    late: int = 0

    @property
    def rejected(self) -> int:
        return self.bad_checksum + self.truncated + self.bad_header


@dataclass
class UskinParser:
    """Bytes in, frames out; resynchronises after garbage.

    Args:
        expected_taxels: if set, the only taxel counts accepted (a frame claiming another count is
            treated as noise), which makes a false sync on random bytes rarer still.

    >>> frame = encode_frame(1, 2, 7, [[32768, 32768, 30000]] * 24)
    >>> parser = UskinParser()
    >>> [(f.board, f.sensor, f.sequence, f.counts.shape) for f in parser.feed(b"\\x00junk" + frame)]
    [(1, 2, 7, (24, 3))]
    >>> parser.stats.garbage_bytes
    5
    """

    expected_taxels: frozenset[int] | None = None
    stats: ParserStats = field(default_factory=ParserStats)
    _buffer: bytearray = field(default_factory=bytearray, repr=False)
    _last_sequence: dict[tuple[int, int], int] = field(default_factory=dict, repr=False)

    def reset(self) -> None:
        """Forget buffered bytes (call when the port was lost); a partial frame counts as truncated.
        Sequence tracking restarts too, so the gap across a replug is not counted as lost frames."""
        if self._buffer.startswith(SYNC) or (len(self._buffer) == 1 and self._buffer[0] == SYNC[0]):
            self.stats.truncated += 1
        else:
            self.stats.garbage_bytes += len(self._buffer)
        self._buffer.clear()
        self._last_sequence.clear()

    def feed(self, data: bytes) -> list[UskinFrame]:
        """Append ``data`` and return every complete, valid, in-order frame now in the buffer."""
        out: list[UskinFrame] = []
        if not self._buffer and type(data) is bytes and len(data) <= _FAST_PATH_BYTES:
            # the live reader's common case, a period's whole frames: taken straight off the read
            pos, end = 0, len(data)
            while pos < end and (frame := self._frame_at(data, pos)) is not None:
                out.append(frame)
                pos += HEADER_SIZE + 6 * data[pos + 6] + CRC_SIZE
            if pos == end:
                return self._in_order(out)
            data = data[pos:]  # the rest (a partial frame, noise) takes the general path
        buf = self._buffer
        buf += data
        stats = self.stats
        view = memoryview(buf)
        pos = 0
        end = len(buf)
        try:
            while True:
                start = buf.find(SYNC, pos)
                if start < 0:
                    # keep a trailing 0xAA: it may be the first half of the next sync word
                    keep = 1 if end > pos and buf[end - 1] == SYNC[0] else 0
                    stats.garbage_bytes += end - pos - keep
                    pos = end - keep
                    break
                stats.garbage_bytes += start - pos
                pos = start
                if end - start < HEADER_SIZE:
                    break
                n_taxels = buf[start + 6]
                if not 1 <= n_taxels <= MAX_TAXELS or (
                    self.expected_taxels is not None and n_taxels not in self.expected_taxels
                ):
                    stats.bad_header += 1
                    pos = start + 1
                    continue
                stop = start + HEADER_SIZE + 6 * n_taxels
                if end - stop < CRC_SIZE:
                    break
                if binascii.crc_hqx(view[start + 2 : stop], CRC_INIT) != (buf[stop] << 8 | buf[stop + 1]):
                    if buf.find(SYNC, start + 2, stop) >= 0:
                        stats.truncated += 1
                    else:
                        stats.bad_checksum += 1
                    pos = start + 1
                    continue
                pos = self._accept_run(buf, view, start, n_taxels, out)
        finally:
            view.release()
        del buf[:pos]
        return self._in_order(out)

    def _frame_at(self, data: bytes, pos: int) -> UskinFrame | None:
        """The whole valid frame at ``pos`` of immutable ``data``; None if there is none."""
        if len(data) - pos < HEADER_SIZE:
            return None
        sync, board, sensor, sequence, n_taxels = _unpack_header(data, pos)
        crc_end = pos + HEADER_SIZE + 6 * n_taxels
        if sync != SYNC or crc_end + CRC_SIZE > len(data) or not 1 <= n_taxels <= MAX_TAXELS or (
            self.expected_taxels is not None and n_taxels not in self.expected_taxels
        ) or _crc(data[pos + 2 : crc_end], CRC_INIT) != data[crc_end] << 8 | data[crc_end + 1]:
            return None
        return _new_tuple(UskinFrame, (board, sensor, sequence, data, pos))  # no keyword parsing

    def _accept_run(self, buf: bytearray, view: memoryview, start: int, n_taxels: int,
                    out: list[UskinFrame]) -> int:
        """Accept the valid frame at ``start`` and every valid frame of the same size that follows
        it back to back; returns the position after the run.

        This is the hot path of a backlog: a clean stream is one run per ``feed``. Each frame
        costs a header check and one CRC call (C); the run is copied out of the buffer once.
        """
        size = frame_size(n_taxels)
        crc_end = size - CRC_SIZE
        crc = binascii.crc_hqx
        stop = len(buf) - size
        offset = start + size  # the first frame is known good
        while (
            offset <= stop
            and buf[offset] == 0xAA
            and buf[offset + 1] == 0x55
            and buf[offset + 6] == n_taxels
            and crc(view[offset + 2 : offset + crc_end], CRC_INIT)
            == buf[offset + crc_end] << 8 | buf[offset + crc_end + 1]
        ):
            offset += size
        run = bytes(view[start:offset])  # the frames outlive the buffer they came in
        frames = [_new_tuple(UskinFrame, (run[o + 2], run[o + 3], run[o + 4] << 8 | run[o + 5], run, o))
                  for o in range(0, offset - start, size)]
        out.extend(frames)
        return offset

    def _in_order(self, frames: list[UskinFrame]) -> list[UskinFrame]:
        """The frames whose sequence number moves on, per (board, sensor), counted in ``frames``;
        a jump of k > 1 counts k - 1 lost frames (``gaps``). A repeat of the newest number
        (``duplicates``) or one up to :data:`REORDER_WINDOW` behind it (``late``) is dropped, so
        an old reading never replaces a newer one."""
        last_sequence, stats = self._last_sequence, self.stats
        kept = []
        for frame in frames:
            key = (frame[0], frame[1])
            sequence = frame[2]
            last = last_sequence.get(key)
            if last is not None:
                jump = (sequence - last) % SEQUENCE_MODULO
                if jump == 0:
                    stats.duplicates += 1
                    continue
                if jump >= SEQUENCE_MODULO - REORDER_WINDOW:
                    stats.late += 1
                    continue
                stats.gaps += jump - 1
            last_sequence[key] = sequence
            kept.append(frame)
        stats.frames += len(kept)
        return kept
