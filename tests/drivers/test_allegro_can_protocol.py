"""The Allegro frame table and codec: golden frames from the published facts, round trips, fuzz.

Golden values are computed by hand from reference/allegro.md §1 (ids, byte order, scalings), not
from the codec, so a mistake shared by the driver and our emulator cannot hide here.
"""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from handsdk.drivers.allegro_can import protocol as p
from handsdk.interfaces.errors import ProtocolError

int16 = st.integers(-32768, 32767)
fingers = st.integers(0, 3)
hand_ids = st.integers(0, 3)


# -- golden frames (§1.3 table, hand 0 and others) ------------------------------------------------
@pytest.mark.parametrize(("frame", "can_id", "data", "remote"), [
    (p.servo_on(), 0x100, b"", False),
    (p.servo_off(), 0x104, b"", False),
    (p.servo_on(hand_id=2), 0x102, b"", False),
    (p.set_torque(0, [0, 0, 0, 0]), 0x180, bytes(8), False),
    (p.set_torque(1, [1, 2, 3, 4]), 0x184, bytes([1, 0, 2, 0, 3, 0, 4, 0]), False),
    (p.set_torque(3, [-1, 0, 0, 0], hand_id=1), 0x18D, bytes([0xFF, 0xFF, 0, 0, 0, 0, 0, 0]), False),
    (p.set_period(3, 0, 0), 0x204, bytes([3, 0, 0, 0, 0, 0]), False),
    (p.set_period(3, 0, 500), 0x204, bytes([3, 0, 0, 0, 0xF4, 0x01]), False),
    (p.request("HAND_INFO"), 0x200, b"", True),
    (p.request("SERIAL"), 0x220, b"", True),
    (p.request("FINGER_POSE", 2), 0x088, b"", True),
    (p.request("TEMPERATURE", 3), 0x0EC, b"", True),
    (p.request("IMU"), 0x0C0, b"", True),
    (p.finger_positions(3, [0, 0, 0, 0]), 0x08C, bytes(8), False),
    (p.config(0x01, 2, 0), 0x1A0, bytes([1, 2, 0, 0, 0, 0]), False),
])
def test_golden_frames(frame: p.RawFrame, can_id: int, data: bytes, remote: bool) -> None:
    assert frame == p.RawFrame(can_id, data, remote)


def test_golden_position_decode() -> None:
    # §1.5: one count is 333.3/65536 degrees; 0x1000 = 4096 counts = 20.83 degrees.
    raw = p.RawFrame(0x084, bytes([0x00, 0x10, 0x00, 0xF0, 0x01, 0x00, 0xFF, 0xFF]))
    msg = p.decode(raw)
    assert msg == p.FingerPositions(1, (4096, -4096, 1, -1))
    rad = p.counts_to_radians(msg.counts)
    assert rad[0] == pytest.approx(math.radians(4096 * 333.3 / 65536))
    assert pytest.approx(8.876e-5, rel=1e-3) == p.RAD_PER_COUNT


def test_golden_hand_info_and_serial() -> None:
    # §1.4: hw 0x0400 (byte1 = 4 -> V4), fw 0x0102, left (byte4 != 0), 41 C, servo on + high temp.
    info = p.decode(p.RawFrame(0x200, bytes([0x00, 0x04, 0x02, 0x01, 0x01, 41, 0b011])))
    assert info == p.HandInfo(0x0400, 0x0102, True, 41, p.HandStatus(True, True, False))
    serial = p.decode(p.RawFrame(0x220, b"A080R123"))
    assert isinstance(serial, p.SerialNumber) and serial.full == "SAH040A080R123"


def test_temperature_layouts_disagree_as_published() -> None:
    data = bytes([40, 41, 42, 43, 0, 0, 0, 0])
    frame = p.RawFrame(0x0E4, data)  # TEMPERATURE 1
    assert p.decode(frame, "per_joint") == p.Temperature(1, (40, 41, 42, 43))
    assert p.decode(frame, "int32") == p.Temperature(1, (struct.unpack("<i", data[:4])[0],))
    assert p.decode(p.RawFrame(0x0E4, bytes([55, 0, 0, 0])), "int32") == p.Temperature(1, (55,))


def test_scalings_published_constants() -> None:
    assert p.duty_to_pwm([1.0, -0.3125, 0.0]).tolist() == [1200, -375, 0]
    assert p.duty_to_pwm([100.0]).tolist() == [32767]
    assert p.radians_to_counts([10.0]).tolist() == [32767]


def test_table_ids_are_unique_and_fit_11_bits() -> None:
    ids = [cid for f in p.FRAMES for cid in f.ids()]
    assert len(ids) == len(set(ids))
    assert max(p.can_id(cid, 3) for cid in ids) <= 0x7FF


def test_errors() -> None:
    with pytest.raises(ProtocolError, match="unknown"):
        p.decode(p.RawFrame(p.can_id(0xF2), bytes(8)))
    with pytest.raises(ProtocolError, match="DLC 6"):
        p.decode(p.RawFrame(0x080, bytes(6)))
    with pytest.raises(ProtocolError, match="hand id"):
        p.servo_on(hand_id=4)
    with pytest.raises(ProtocolError):
        p.set_torque(4, [0, 0, 0, 0])
    with pytest.raises(ProtocolError):
        p.set_torque(0, [40000, 0, 0, 0])
    with pytest.raises(ProtocolError):
        p.request("SET_TORQUE")
    with pytest.raises(ProtocolError):
        p.serial_number("short")


# -- round trips -------------------------------------------------------------------------------------
@given(fingers, st.tuples(int16, int16, int16, int16), hand_ids)
def test_torque_and_position_round_trip(finger: int, values: tuple[int, int, int, int], hand_id: int) -> None:
    torque = p.set_torque(finger, values, hand_id)
    assert p.split_id(torque.arbitration_id) == (0x60 + finger, hand_id)
    assert p.decode(torque) == p.TorqueCommand(finger, values)
    pose = p.finger_positions(finger, values, hand_id)
    assert p.decode(pose) == p.FingerPositions(finger, values)
    assert p.decode_positions(pose.data) == values


@given(st.integers(0, 65535), st.integers(0, 65535), st.integers(0, 65535), hand_ids)
def test_period_round_trip(a: int, b: int, c: int, hand_id: int) -> None:
    assert p.decode(p.set_period(a, b, c, hand_id)) == p.PeriodCommand(a, b, c)


@given(st.integers(0, 65535), st.integers(0, 65535), st.booleans(), st.integers(0, 255),
       st.booleans(), st.booleans(), st.booleans())
def test_hand_info_round_trip(hw: int, fw: int, left: bool, temp: int, a: bool, b: bool, c: bool) -> None:
    info = p.HandInfo(hw, fw, left, temp, p.HandStatus(a, b, c))
    assert p.decode(p.hand_info(info)) == info


@given(st.text(alphabet=st.characters(min_codepoint=32, max_codepoint=126), min_size=8, max_size=8))
def test_serial_round_trip(text: str) -> None:
    assert p.decode(p.serial_number(text)) == p.SerialNumber(text)


@given(fingers, st.tuples(*[st.integers(0, 255)] * 4), st.integers(-2**31, 2**31 - 1))
def test_temperature_round_trip(index: int, joints: tuple[int, ...], sensor: int) -> None:
    assert p.decode(p.temperature(index, joints, "per_joint"), "per_joint") == p.Temperature(index, joints)
    assert p.decode(p.temperature(index, [sensor], "int32"), "int32") == p.Temperature(index, (sensor,))


@given(st.integers(0, 65535), st.integers(0, 65535), st.integers(0, 65535))
def test_imu_round_trip(r: int, pi: int, y: int) -> None:
    assert p.decode(p.imu(r, pi, y)) == p.ImuReading(r, pi, y)


@given(st.lists(st.floats(-2.9, 2.9), min_size=16, max_size=16))
def test_counts_round_trip_within_half_a_count(rad: list[float]) -> None:
    back = p.counts_to_radians(p.radians_to_counts(rad))
    assert np.all(np.abs(back - np.array(rad)) <= p.RAD_PER_COUNT / 2 + 1e-12)


@given(st.lists(st.floats(-27.0, 27.0), min_size=1, max_size=16))
def test_duty_round_trip_within_half_a_count(duty: list[float]) -> None:
    back = p.pwm_to_duty(p.duty_to_pwm(duty))
    assert np.all(np.abs(back - np.array(duty)) <= 0.5 / p.PWM_PER_DUTY + 1e-12)


@settings(max_examples=500)
@given(st.integers(0, 0x7FF), st.binary(max_size=8), st.booleans(),
       st.sampled_from(["int32", "per_joint"]))
def test_fuzz_decode_never_raises_anything_but_protocol_error(can_id: int, data: bytes, remote: bool,
                                                              layout: p.TemperatureLayout) -> None:
    try:
        p.decode(p.RawFrame(can_id, b"" if remote else data, remote), layout)
    except ProtocolError:
        pass


@given(st.lists(int16, min_size=16, max_size=16))
def test_fast_torque_payloads_match_the_table(pwm: list[int]) -> None:
    fast = p.hand_torque_payloads(pwm)
    assert fast == tuple(p.set_torque(f, pwm[4 * f:4 * f + 4]).data for f in range(4))
