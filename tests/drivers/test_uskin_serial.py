"""UskinSerialTactileArray against the pty board emulator: reading, faults, unplug/replug, the kit."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import pytest

from handsdk.backends import RigResources, backend_class
from handsdk.drivers.uskin_serial.config import UskinSerialConfig
from handsdk.drivers.uskin_serial.driver import UskinSerialTactileArray
from handsdk.interfaces import ConfigurationError, DeviceNotFoundError
from handsdk.sim.emulators.uskin_serial import UskinBoardEmulator, rest_counts
from handsdk.testing.tactile import check_tactile_array


def wait_until(condition: Callable[[], bool], timeout: float = 5.0) -> bool:
    """Poll a condition (threads deliver frames); the timeout only bounds a hung test."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.002)
    return True


@pytest.fixture
def board():
    emulator = UskinBoardEmulator({0: rest_counts(), 3: rest_counts(rest=(100.0, 200.0, 300.0))}, rate_hz=500)
    yield emulator
    emulator.close()


def _config(board: UskinBoardEmulator, **kw) -> UskinSerialConfig:
    return UskinSerialConfig(port=board.path, backoff_initial=0.01, backoff_max=0.05, **kw)


def test_reads_the_configured_sensor(board):
    board.start()
    with UskinSerialTactileArray("index", _config(board, sensor_id=3)) as tip:
        frame = tip.read()
        assert frame.counts.shape == (24, 3)
        assert frame.counts[0].tolist() == [100.0, 200.0, 300.0]
        assert frame.source == "index" and frame.layout == "seed_fingertip_24"


def test_tare_zeroes_forces(board):
    board.start()
    with UskinSerialTactileArray("index", _config(board)) as tip:
        tip.tare(n_samples=5)
        assert np.allclose(tip.read().forces, 0.0)


def test_faults_are_counted_and_the_stream_goes_on(board):
    board.start()
    with UskinSerialTactileArray("index", _config(board)) as tip:
        board.stop()  # from here on, frames go out one emit() at a time
        time.sleep(0.01)
        start = tip.stats.frames
        board.inject_noise(300)
        board.inject_bad_checksum(2)
        board.inject_truncated(1)
        board.inject_gap(4)
        for _ in range(10):
            board.emit()
        assert wait_until(lambda: tip.stats.frames >= start + 2 * 10 - 2 * 2 - 1)
        stats = tip.stats
        assert stats.bad_checksum == 2 and stats.truncated == 1
        assert stats.garbage_bytes >= 300
        assert stats.gaps >= 2 * 4


def test_survives_unplug_and_replug(board):
    board.start()
    with UskinSerialTactileArray("index", _config(board)) as tip:
        before = tip.read().timestamp
        board.unplug()
        assert wait_until(lambda: tip._link.port.failures > 0)
        stale = tip.read()  # still answers, with the last frame; its age grows
        assert stale.timestamp >= before
        board.replug()
        assert wait_until(lambda: tip.reconnects >= 1 and tip.read().timestamp > stale.timestamp)


def test_wrong_sensor_id_is_not_found(board):
    board.start()
    tip = UskinSerialTactileArray("index", _config(board, sensor_id=9, connect_timeout=0.2))
    with pytest.raises(DeviceNotFoundError, match="sensor 9"):
        tip.connect()


def test_missing_port_is_not_found(tmp_path):
    tip = UskinSerialTactileArray("index", UskinSerialConfig(port=str(tmp_path / "nothing")))
    with pytest.raises(DeviceNotFoundError, match="cannot open serial port"):
        tip.connect()


def test_config_refuses_unknown_keys():
    with pytest.raises(ValueError):
        UskinSerialConfig(port="/dev/ttyUSB0", baud=9600)


def test_registered_and_built_from_config(board):
    board.start()
    cls = backend_class("tactile", "uskin_serial")
    assert cls is UskinSerialTactileArray
    resources = RigResources(config=None)
    a = cls.from_config("index", _config(board, sensor_id=0), resources)
    b = cls.from_config("thumb", _config(board, sensor_id=3), resources)
    assert a._link is b._link  # one reader per port
    with a, b:
        assert a.read().counts[0, 0] != b.read().counts[0, 0]


def test_unknown_layout_is_a_configuration_error(board):
    with pytest.raises(ConfigurationError):
        UskinSerialTactileArray("index", _config(board, layout="no_such_layout"))


def test_conformance_kit(board):
    board.start()
    assert len(check_tactile_array(lambda: UskinSerialTactileArray("index", _config(board)))) == 9


def test_emulator_backed_by_the_mujoco_world_passes_the_kit():
    world_module = pytest.importorskip("handsdk.sim.world")
    from handsdk.sim.config import SimConfig

    world = world_module.World(SimConfig())
    emulator = UskinBoardEmulator({0: lambda: world.taxel_counts("index")}, rate_hz=500)
    emulator.start()
    try:
        make = lambda: UskinSerialTactileArray("index", _config(emulator))  # noqa: E731
        check_tactile_array(make)
        with make() as tip:  # the wire carries the world's counts, quantised to uint16
            assert np.allclose(tip.read().counts, np.clip(np.rint(world.taxel_counts("index")), 0, 65535),
                               atol=200.0)
    finally:
        emulator.close()


def test_a_stalled_board_times_out_then_recovers(board):
    from handsdk.interfaces import DeviceTimeoutError

    board.start()
    with UskinSerialTactileArray("index", _config(board, frame_timeout=0.05)) as tip:
        tip.tare(n_samples=2)
        board.stall(0.5)
        time.sleep(0.05)  # let frames in flight arrive
        with pytest.raises(DeviceTimeoutError, match="no new frame"):
            tip.tare(n_samples=50)
        stale = tip.read()
        assert wait_until(lambda: tip.read().timestamp > stale.timestamp)


def test_reconnecting_the_same_array_waits_for_fresh_frames(board):
    board.start()
    tip = UskinSerialTactileArray("index", _config(board, connect_timeout=0.3))
    with tip:
        tip.read()
    board.stop()
    with pytest.raises(DeviceNotFoundError):
        tip.connect()  # the board is silent now: an old frame must not pass for a live one


def test_a_layout_that_does_not_fit_the_frames_is_refused_at_connect():
    # issue 38 item 13: 16-taxel frames against the 24-taxel default layout
    emulator = UskinBoardEmulator({0: rest_counts(n_taxels=16)}, rate_hz=500)
    emulator.start()
    try:
        tip = UskinSerialTactileArray("index", _config(emulator))
        with pytest.raises(ConfigurationError, match="sends 16 taxels, but layout 'seed_fingertip_24' has 24"):
            tip.connect()
        assert tip.state.value == "closed"
        with UskinSerialTactileArray("index", _config(emulator, layout="xela_uspa44_16")) as fitting:
            assert fitting.tare(3).shape == (16, 3)
    finally:
        emulator.close()


def test_frames_that_change_size_after_connect_are_a_protocol_error(board):
    from handsdk.interfaces import ProtocolError

    board.start()
    with UskinSerialTactileArray("index", _config(board)) as tip:
        tip.read()
        board.sensors[0] = rest_counts(n_taxels=16)
        assert wait_until(lambda: tip._link.latest(None, 0)[1].counts.shape[0] == 16)
        with pytest.raises(ProtocolError, match="sends 16 taxels"):
            tip.read()
        with pytest.raises(ProtocolError, match="sends 16 taxels"):
            tip.tare(2)


def test_a_reader_that_dies_is_a_fault_not_stale_frames(board, monkeypatch):
    from handsdk.interfaces import DeviceFaultError

    board.start()
    with UskinSerialTactileArray("index", _config(board)) as tip:
        tip.read()

        def broken(data: bytes) -> list:
            raise RuntimeError("injected: a parser bug")

        monkeypatch.setattr(tip._link.parser, "feed", broken)
        assert wait_until(lambda: tip._link.failure is not None)
        with pytest.raises(DeviceFaultError, match="reader thread .* died"):
            tip.read()
        with pytest.raises(DeviceFaultError, match="reader thread .* died"):
            tip.tare(2)


def test_duplicated_and_late_frames_never_replace_the_newest_reading():
    sent = [0]  # how many frames the board has made; each reads 30000 + its number

    def rising() -> np.ndarray:
        sent[0] += 1
        return np.full((24, 3), 30000.0 + sent[0])

    emulator = UskinBoardEmulator({0: rising})
    emulator.start()
    try:
        with UskinSerialTactileArray("index", _config(emulator)) as tip:
            emulator.stop()  # from here on, frames go out one emit() at a time
            for _ in range(5):
                emulator.emit()
            assert wait_until(lambda: tip.read().counts[0, 0] == 30000.0 + sent[0])
            emulator.inject_duplicate()
            emulator.inject_late(3)
            emulator.emit()  # the next frame, then its duplicate
            emulator.emit()  # the next frame, then the one three before it
            assert wait_until(lambda: tip.stats.duplicates == 1 and tip.stats.late == 1)
            assert tip.read().counts[0, 0] == 30000.0 + sent[0] and tip.stats.gaps == 0
    finally:
        emulator.close()
