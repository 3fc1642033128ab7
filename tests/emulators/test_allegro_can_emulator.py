"""The Allegro firmware emulator, stepped by hand (no threads), seen from a raw CAN bus."""

from __future__ import annotations

import itertools
import time

import can
import numpy as np
import pytest

from handsdk.drivers import _can
from handsdk.drivers.allegro_can import protocol as p
from handsdk.hands import allegro
from handsdk.sim.emulators.allegro_can import UNKNOWN_COMMAND_ID, AllegroCanEmulator, StaticPlant

_names = itertools.count()


@pytest.fixture
def rig():
    channel = f"emulator-test-{next(_names)}"
    host = can.Bus(interface="virtual", channel=channel)
    plant = StaticPlant()
    emulator = AllegroCanEmulator(channel=channel, plant=plant)
    yield host, emulator, plant
    emulator.close()
    host.shutdown()


def send(host: can.BusABC, emulator: AllegroCanEmulator, *frames: p.RawFrame) -> None:
    for frame in frames:
        _can.send(host, frame)
    emulator.service()


def received(host: can.BusABC) -> list[_can.Received]:
    out = []
    while (m := host.recv(timeout=0.0)) is not None:
        out.append(_can.from_message(m))
    return out


def test_identity_replies(rig) -> None:
    host, emulator, _ = rig
    send(host, emulator, p.request("HAND_INFO"), p.request("SERIAL"))
    info, serial = (p.decode(r) for r in received(host))
    assert isinstance(info, p.HandInfo) and not info.is_left and info.hardware_version >> 8 == 4
    assert info.status == p.HandStatus(False, False, False)
    assert serial == p.SerialNumber("EMU00001")
    send(host, emulator, p.servo_on(), p.request("HAND_INFO"))
    assert p.decode(received(host)[0]).status.is_servo_on  # type: ignore[union-attr]


def test_streams_quantised_positions_at_the_set_period(rig) -> None:
    host, emulator, plant = rig
    emulator.tick()
    assert received(host) == []  # no SET_PERIOD yet: silent, as the firmware is
    send(host, emulator, p.set_period(3, 0, 0))
    emulator.tick()
    frames = received(host)
    assert [f.arbitration_id for f in frames] == [0x080, 0x084, 0x088, 0x08C]
    counts = np.concatenate([p.decode(f).counts for f in frames])  # type: ignore[union-attr]
    np.testing.assert_array_equal(counts, p.radians_to_counts(plant.positions))


def test_torque_reaches_the_plant_only_with_servo_on(rig) -> None:
    host, emulator, plant = rig
    send(host, emulator, p.set_torque(0, [600, 0, 0, 0]))
    emulator.tick()
    assert not plant.torques.any()
    send(host, emulator, p.servo_on(), p.set_torque(0, [600, 0, 0, 0]))
    emulator.tick()
    assert plant.torques[0] == pytest.approx(0.5 * allegro.DUTY_TO_NEWTON_METRE)
    send(host, emulator, p.servo_off())
    emulator.tick()
    assert not plant.torques.any()


def test_mujoco_plant_moves_under_torque() -> None:
    from handsdk.sim.emulators.allegro_can import world_plant

    channel = f"emulator-test-{next(_names)}"
    host = can.Bus(interface="virtual", channel=channel)
    with AllegroCanEmulator(channel=channel, plant=world_plant()) as emulator:
        before = emulator.plant.hand_positions()[5]
        send(host, emulator, p.servo_on(), p.set_torque(1, [0, 300, 0, 0]))
        for _ in range(20):
            emulator.tick()
        assert emulator.plant.hand_positions()[5] > before + 0.01
    host.shutdown()


@pytest.mark.parametrize("layout", ["int32", "per_joint"])
def test_temperature_rises_under_sustained_torque(rig, layout: str) -> None:
    host, emulator, _ = rig
    emulator.temperature_layout = layout
    emulator.thermal.heating_c_per_s = 5000.0
    send(host, emulator, p.set_period(3, 0, 3), p.servo_on(), p.set_torque(3, [0, 0, 270, 0]))
    for _ in range(5):
        emulator.tick()
    temps = [p.decode(f, layout) for f in received(host) if p.frame_type(f.arbitration_id).name == "TEMPERATURE"]
    assert len(temps) == 20
    first, last = temps[3].celsius, temps[-1].celsius  # TEMPERATURE 3 (the thumb)
    assert max(last) > max(first) and len(last) == (1 if layout == "int32" else 4)
    for _ in range(100):
        emulator.tick()
    send(host, emulator, p.request("HAND_INFO"))
    info = [p.decode(f) for f in received(host) if f.arbitration_id == 0x200][0]
    assert info.status.is_over_temperature  # type: ignore[union-attr]


def _cycle(host, emulator) -> list[_can.Received]:
    received(host)
    emulator.tick()
    return received(host)


@pytest.fixture
def streaming(rig):
    host, emulator, _plant = rig
    send(host, emulator, p.set_period(3, 0, 0))
    return host, emulator


def test_fault_drop(streaming) -> None:
    host, emulator = streaming
    emulator.faults.drop_probability = 1.0
    assert _cycle(host, emulator) == []


def test_fault_duplicate(streaming) -> None:
    host, emulator = streaming
    emulator.faults.duplicate_probability = 1.0
    ids = [f.arbitration_id for f in _cycle(host, emulator)]
    assert ids == [0x080, 0x080, 0x084, 0x084, 0x088, 0x088, 0x08C, 0x08C]


def test_fault_wrong_dlc(streaming) -> None:
    host, emulator = streaming
    emulator.faults.wrong_dlc_probability = 1.0
    frames = _cycle(host, emulator)
    assert len(frames) == 4 and all(len(f.data) == 6 for f in frames)
    with pytest.raises(p.ProtocolError):
        p.decode(frames[0])


def test_fault_unknown_id(streaming) -> None:
    host, emulator = streaming
    emulator.faults.unknown_id_probability = 1.0
    frames = _cycle(host, emulator)
    assert frames[-1].arbitration_id == p.can_id(UNKNOWN_COMMAND_ID) and p.frame_type(frames[-1].arbitration_id) is None


def test_fault_late(streaming) -> None:
    host, emulator = streaming
    emulator.faults.late_probability = 1.0
    emulator.faults.late_s = 0.001
    assert _cycle(host, emulator) == []
    time.sleep(0.002)
    emulator.service()
    assert len(received(host)) == 4


def test_fault_silence_and_status_bits(streaming) -> None:
    host, emulator = streaming
    emulator.faults.silent = True
    assert _cycle(host, emulator) == []
    send(host, emulator, p.request("HAND_INFO"), p.servo_on())
    assert received(host) == [] and emulator.is_servo_on  # it still obeys, it just never talks
    emulator.faults.silent = False
    emulator.faults.over_temperature = True
    emulator.faults.internal_fault = True
    send(host, emulator, p.request("HAND_INFO"))
    status = p.decode(received(host)[0]).status  # type: ignore[union-attr]
    assert status.is_over_temperature and status.has_internal_fault


def test_other_hand_ids_are_ignored(rig) -> None:
    host, emulator, _ = rig
    send(host, emulator, p.servo_on(hand_id=1), p.request("SERIAL", hand_id=1))
    assert not emulator.is_servo_on and received(host) == []


def test_lockstep_waits_for_four_torques(rig) -> None:
    host, emulator, _ = rig
    send(host, emulator, p.set_period(3, 0, 0))
    for finger in range(4):  # answer the cycle in advance
        _can.send(host, p.set_torque(finger, [0, 0, 0, 0]))
    assert emulator.run_lockstep(1, timeout=0.5) > 0
    with pytest.raises(TimeoutError):
        emulator.run_lockstep(1, timeout=0.01)
