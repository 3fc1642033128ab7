"""The uSkin frame codec and parser: golden bytes, round trips, corruption and random-byte fuzzing."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from handsdk.drivers.uskin_serial.protocol import (
    HEADER_SIZE,
    UskinParser,
    crc16,
    encode_frame,
    frame_size,
)


def _frame(seq: int = 0, sensor: int = 0, n: int = 24, value: int = 30000) -> bytes:
    return encode_frame(1, sensor, seq, np.full((n, 3), value))


def test_crc_is_ccitt_false():
    assert crc16(b"123456789") == 0x29B1  # the catalogued check value of CRC-16/CCITT-FALSE


def test_golden_frame_written_by_hand():
    # one taxel x=0x0102 y=0x0304 z=0x0506, board 1, sensor 2, seq 0x0A0B; CRC over bytes 2..12
    body = bytes([0xAA, 0x55, 1, 2, 0x0A, 0x0B, 1, 1, 2, 3, 4, 5, 6])
    golden = body + crc16(body[2:]).to_bytes(2, "big")
    assert encode_frame(2 - 1, 2, 0x0A0B, [[0x0102, 0x0304, 0x0506]]) == golden
    (frame,) = UskinParser().feed(golden)
    assert (frame.board, frame.sensor, frame.sequence) == (1, 2, 0x0A0B)
    assert frame.counts.tolist() == [[0x0102, 0x0304, 0x0506]]


def test_frame_size_of_a_24_taxel_fingertip():
    assert frame_size(24) == len(_frame()) == 153


def test_split_anywhere_gives_the_same_frames():
    data = b"".join(_frame(seq) for seq in range(5))
    for cut in range(len(data)):
        parser = UskinParser()
        frames = parser.feed(data[:cut]) + parser.feed(data[cut:])
        assert [f.sequence for f in frames] == list(range(5))


def test_resynchronises_after_garbage_and_counts_it():
    parser = UskinParser()
    frames = parser.feed(b"\x00\xaa\x13\x55garbage" + _frame(0) + b"\xaa\x55\xff" + _frame(1))
    assert [f.sequence for f in frames] == [0, 1]
    assert parser.stats.garbage_bytes > 0 and parser.stats.bad_header == 1


def test_bad_checksum_rejected_and_counted():
    bad = bytearray(_frame(0))
    bad[HEADER_SIZE + 3] ^= 0x40
    parser = UskinParser()
    frames = parser.feed(bytes(bad) + _frame(1))
    assert [f.sequence for f in frames] == [1]
    assert parser.stats.bad_checksum == 1


def test_truncated_frame_rejected_and_counted():
    parser = UskinParser()
    frames = parser.feed(_frame(0)[:80] + _frame(1) + _frame(2))
    assert [f.sequence for f in frames] == [1, 2]
    assert parser.stats.truncated == 1


def test_partial_frame_at_reset_counts_as_truncated():
    parser = UskinParser()
    assert parser.feed(_frame(0)[:40]) == []
    parser.reset()
    assert parser.stats.truncated == 1
    assert [f.sequence for f in parser.feed(_frame(5))] == [5]


def test_gaps_by_sequence_number_per_sensor_and_across_wrap():
    parser = UskinParser()
    parser.feed(_frame(0, sensor=0) + _frame(0, sensor=1) + _frame(3, sensor=0) + _frame(1, sensor=1))
    assert parser.stats.gaps == 2
    parser.feed(_frame(60000, sensor=1) + _frame(65535, sensor=1) + _frame(0, sensor=1))
    assert parser.stats.gaps == 2 + 59998 + 5534  # 2..59999 and 60001..65534 lost, then a clean wrap
    parser.feed(_frame(3, sensor=1))  # 1 and 2 lost across the wrap
    assert parser.stats.gaps == 2 + 59998 + 5534 + 2 and parser.stats.late == 0


def test_duplicated_and_late_frames_are_dropped_and_counted():
    # a board that resends a frame, or a frame that arrives behind newer ones (issue 38's late
    # and duplicated messages): neither may replace the newest reading nor count as lost frames
    parser = UskinParser()
    kept = parser.feed(_frame(10) + _frame(11) + _frame(11) + _frame(9) + _frame(12))
    assert [f.sequence for f in kept] == [10, 11, 12]
    assert parser.stats.duplicates == 1 and parser.stats.late == 1 and parser.stats.gaps == 0
    assert parser.feed(_frame(12)) == [] and parser.stats.duplicates == 2  # fast path: the same
    assert [f.sequence for f in parser.feed(_frame(65535 - 2000))] == [65535 - 2000]  # far behind: a wrap


def test_expected_taxels_filters_other_sizes():
    parser = UskinParser(expected_taxels=frozenset({24}))
    frames = parser.feed(_frame(0, n=16) + _frame(1))
    assert [f.sequence for f in frames] == [1]


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=4000), st.integers(1, 64))
def test_any_byte_stream_never_crashes_and_accepts_nothing(data, chunk):
    parser = UskinParser()
    frames = []
    for start in range(0, len(data), chunk):
        frames += parser.feed(data[start : start + chunk])
    assert frames == []


counts_strategy = st.integers(1, 64).flatmap(
    lambda n: st.lists(st.tuples(*[st.integers(0, 65535)] * 3), min_size=n, max_size=n))


@settings(max_examples=150, deadline=None)
@given(st.integers(0, 255), st.integers(0, 255), st.integers(0, 65535), counts_strategy)
def test_round_trip(board, sensor, seq, counts):
    (frame,) = UskinParser().feed(encode_frame(board, sensor, seq, counts))
    assert (frame.board, frame.sensor, frame.sequence) == (board, sensor, seq)
    assert frame.counts.tolist() == [list(c) for c in counts]


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(["ok", "flip", "cut", "noise"]), st.binary(min_size=1, max_size=40),
                          st.integers(0, 10_000)), min_size=1, max_size=12))
def test_corrupted_frames_are_never_accepted(plan):
    """Every accepted frame is one of the intact frames sent, in order."""
    stream = b""
    intact = []
    for seq, (kind, noise, where) in enumerate(plan):
        frame = bytearray(_frame(seq, value=1000 + seq))
        if kind == "ok":
            intact.append(seq)
        elif kind == "flip":
            frame[2 + where % (len(frame) - 2)] ^= 1 << (where % 8)
        elif kind == "cut":
            frame = frame[: 1 + where % (len(frame) - 1)]
        else:
            frame = bytearray(noise) + frame
            intact.append(seq)
        stream += bytes(frame)
    frames = UskinParser().feed(stream)
    accepted = [f.sequence for f in frames]
    assert set(accepted) <= set(intact) and accepted == sorted(accepted)
    for frame in frames:
        assert np.all(frame.counts == 1000 + frame.sequence)


def test_a_million_random_bytes_give_no_frame():
    rng = np.random.default_rng(1234)
    parser = UskinParser()
    data = rng.bytes(1_000_000)
    frames = [f for start in range(0, len(data), 4096) for f in parser.feed(data[start : start + 4096])]
    assert frames == []
    assert parser.stats.garbage_bytes + parser.stats.rejected > 0


def test_the_documented_example_frame_is_what_encoder_and_parser_agree_on():
    import re
    from pathlib import Path

    doc = (Path(__file__).parents[2] / "docs" / "protocols" / "uskin-serial.md").read_text()
    line = re.search(r"^AA 55 [0-9A-F ]+$", doc, re.MULTILINE)
    assert line is not None
    example = bytes.fromhex(line.group(0))
    assert example[-2:] == b"\x8a\x96"
    assert encode_frame(1, 2, 0x0A0B, [[0x0102, 0x0304, 0x0506]]) == example
    (frame,) = UskinParser().feed(example)
    assert frame.counts.tolist() == [[0x0102, 0x0304, 0x0506]]


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 3), st.integers(1, 64), st.sampled_from(["ok", "flip", "cut", "noise"])),
                min_size=1, max_size=12))
def test_frame_by_frame_feeding_agrees_with_one_bulk_feed(pieces):
    # the one-frame-per-feed fast path and the general path accept the same frames, count the same
    rng = np.random.default_rng(len(pieces))
    parts = []
    for sequence, (sensor, n, kind) in enumerate(pieces):
        frame = bytearray(encode_frame(1, sensor, sequence, rng.integers(0, 65536, (n, 3))))
        if kind == "flip":
            frame[7] ^= 0x01
        elif kind == "cut":
            frame = frame[: len(frame) // 2]
        elif kind == "noise":
            frame = bytearray(rng.bytes(5)) + frame
        parts.append(bytes(frame))
    one_by_one, bulk = UskinParser(), UskinParser()
    split = [(f.sensor, f.sequence, f.counts.tolist()) for part in parts for f in one_by_one.feed(part)]
    whole = [(f.sensor, f.sequence, f.counts.tolist()) for f in bulk.feed(b"".join(parts))]
    assert split == whole
    assert one_by_one.stats.frames == bulk.stats.frames and one_by_one.stats.gaps == bulk.stats.gaps
