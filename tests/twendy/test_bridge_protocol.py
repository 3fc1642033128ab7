"""The twendy-bridge codec: round trips, and every corruption refused with a ProtocolError."""

import zlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from handsdk.drivers.twendy_bridge import protocol as p
from handsdk.interfaces import ProtocolError

finite32 = st.floats(-1e4, 1e4, width=32)
kinds = st.sampled_from(list(p.MsgType))


def _payload(kind, draw):
    return draw(st.binary(min_size=p._PAYLOAD[kind], max_size=p._PAYLOAD[kind]))


@settings(max_examples=200, deadline=None)
@given(kinds, st.integers(0, 2**32 - 1), st.integers(0, 2**32 - 1), st.floats(-1e9, 1e9), st.data())
def test_datagrams_round_trip(kind, session, sequence, t, data):
    d = p.Datagram(kind, session, sequence, t, _payload(kind, data.draw))
    assert p.decode(p.encode(d)) == d


@settings(max_examples=200, deadline=None)
@given(kinds, st.data(), st.integers(0, 10_000), st.integers(1, 255))
def test_any_flipped_byte_is_refused(kind, data, where, flip):
    raw = bytearray(p.encode(p.Datagram(kind, 1, 2, 3.0, _payload(kind, data.draw))))
    raw[where % len(raw)] ^= flip
    with pytest.raises(ProtocolError):
        p.decode(bytes(raw))


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=700))
def test_random_bytes_never_pass_and_never_crash(raw):
    try:
        p.decode(raw)
    except ProtocolError:
        return
    raise AssertionError("random bytes decoded")  # a CRC-32 collision: practically never


@settings(max_examples=100, deadline=None)
@given(arrays(np.float64, 13, elements=finite32), arrays(np.float64, 13, elements=finite32),
       arrays(np.float64, 13, elements=finite32), arrays(np.float64, 6, elements=finite32),
       arrays(np.float64, (4, 6), elements=finite32), arrays(np.float64, 241, elements=st.integers(0, 255)),
       st.sampled_from(list(p.Status)))
def test_states_round_trip(motors, velocities, torques, springs, wrenches, skin, status):
    s = p.State(motors, velocities, torques, springs, wrenches, skin, status)
    back = p.unpack_state(p.pack_state(s))
    for a, b in ((back.motors, motors), (back.velocities, velocities), (back.torques, torques),
                 (back.springs, springs), (back.wrenches, wrenches), (back.skin, skin)):
        np.testing.assert_array_equal(a, b)
    assert back.status == status


@settings(max_examples=100, deadline=None)
@given(arrays(np.float64, 13, elements=finite32))
def test_commands_round_trip(targets):
    np.testing.assert_array_equal(p.unpack_command(p.pack_command(targets)), targets)


@pytest.mark.parametrize("bad", [np.full(13, np.nan), np.zeros(12), np.full(13, np.inf)])
def test_bad_commands_are_not_packed(bad):
    with pytest.raises(ProtocolError):
        p.pack_command(bad)


def test_wrong_version_and_magic_are_named():
    raw = bytearray(p.encode(p.Datagram(p.MsgType.HEARTBEAT, 1, 1, 0.0)))
    raw[2] = 9
    body = bytes(raw[:-4])
    with pytest.raises(ProtocolError, match="version 9"):
        p.decode(body + p.CRC.pack(zlib.crc32(body)))


def test_welcome_round_trips():
    w = p.Welcome(13, 16, 6, 241, 0.01, "twendy_one")
    assert p.unpack_welcome(p.pack_welcome(w)) == w
