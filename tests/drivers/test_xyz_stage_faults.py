"""Issue 38 items 7-10: the stage drivers against emulators that reply late, twice, wrongly or not
at all, raise alarms, reject an axis and send hostile bytes. Nothing may hang past its timeout, and
no action that did not happen may be reported as done."""

from __future__ import annotations

import functools
import json
from collections.abc import Iterator

import numpy as np
import pytest
import serial

from handsdk.backends import build_device
from handsdk.cli import main
from handsdk.config import parse_rig_config
from handsdk.drivers.xyz_stage import grbl, zaber
from handsdk.drivers.xyz_stage.config import XyzSerialStageConfig
from handsdk.drivers.xyz_stage.driver import XyzSerialStage
from handsdk.interfaces import DeviceTimeoutError, SafetyLimitError
from handsdk.interfaces.stage import StageMoveError
from handsdk.sim.emulators.xyz_stage import GrblEmulator, ZaberEmulator
from handsdk.testing.fakes import FakeStage
from handsdk.testing.stage import CHECKS, check_stage

SPEED = 0.01  # m/s, slow enough that a 2 mm move is still running when the kit stops it


def running(emulator: GrblEmulator | ZaberEmulator) -> Iterator[GrblEmulator | ZaberEmulator]:
    emulator.start()
    yield emulator
    emulator.close()


@pytest.fixture
def grbl_emulator():
    yield from running(GrblEmulator(speed=SPEED))


@pytest.fixture
def zaber_emulator():
    yield from running(ZaberEmulator(speed=SPEED))


def grbl_stage(emulator: GrblEmulator, **kw) -> XyzSerialStage:
    config = XyzSerialStageConfig(protocol="grbl", port=emulator.path, reply_timeout=0.3,
                                  grbl_boot_timeout=0.5, home_timeout=5.0, max_speed=SPEED, **kw)
    return XyzSerialStage("stage", config)


def zaber_stage(emulator: ZaberEmulator, **kw) -> XyzSerialStage:
    config = XyzSerialStageConfig(protocol="zaber", port=emulator.path, reply_timeout=0.3,
                                  max_speed=SPEED, **kw)
    return XyzSerialStage("stage", config)


def homed(stage: XyzSerialStage) -> XyzSerialStage:
    stage.activate()
    stage.home()
    return stage


# -- GRBL: replies matched to their own lines (item 7) ----------------------------------------
def test_grbl_late_ok_is_not_taken_for_the_next_lines_error(grbl_emulator):
    """The issue's case: a late ok must not answer the next line and swallow its error:N."""
    with grbl_stage(grbl_emulator) as stage:
        homed(stage)
        grbl_emulator.delay_replies(0.6)  # twice the driver's reply timeout
        with pytest.raises(DeviceTimeoutError, match="late reply"):
            stage.move_to([0.026, 0.0, 0.0])
        grbl_emulator.inject_error(33, match="X30")
        with pytest.raises(grbl.GrblError) as info:
            stage.move_to([0.030, 0.0, 0.0])
        assert info.value.code == 33
        stage.wait_idle()
        assert stage.position()[0] == pytest.approx(0.026, abs=1e-5)  # where the late move went
        assert stage.client.resyncs == 1
        assert stage.move_to([0.028, 0.0, 0.0])[0] == pytest.approx(0.028)  # in step again


def test_grbl_duplicated_ok_is_not_taken_for_the_next_line(grbl_emulator):
    with grbl_stage(grbl_emulator) as stage:
        homed(stage)
        grbl_emulator.duplicate_replies(1)
        stage.move_to([0.002, 0.0, 0.0])
        grbl_emulator.inject_error(33, match="X4")
        with pytest.raises(grbl.GrblError):
            stage.move_to([0.004, 0.0, 0.0])
        assert stage.position()[0] == pytest.approx(0.002, abs=1e-5)


def test_grbl_lost_reply_then_the_next_move_is_matched(grbl_emulator):
    with grbl_stage(grbl_emulator) as stage:
        homed(stage)
        grbl_emulator.drop_replies(1)
        with pytest.raises(DeviceTimeoutError):
            stage.move_to([0.001, 0.0, 0.0])
        stage.move_to([0.003, 0.001, 0.0])
        assert np.allclose(stage.position(), [0.003, 0.001, 0.0], atol=1e-5)


def test_grbl_that_cannot_be_resynchronised_is_halted_and_reset(grbl_emulator):
    with grbl_stage(grbl_emulator) as stage:
        homed(stage)
        grbl_emulator.drop_replies(2)  # the move's ok and the resync's own ok
        with pytest.raises(DeviceTimeoutError):
            stage.move_to([0.004, 0.0, 0.0])
        with pytest.raises(DeviceTimeoutError, match="halted and reset"):
            stage.move_to([0.001, 0.0, 0.0])
        assert grbl_emulator.soft_resets == 1 and grbl_emulator.feed_holds == 1
        assert stage.read().is_homed  # reset at rest: the position held
        stage.move_to([0.001, 0.0, 0.0])
        assert stage.position()[0] == pytest.approx(0.001, abs=1e-5)


def test_grbl_move_that_did_not_happen_is_not_a_success(grbl_emulator):
    """A copy of the last ok that comes only after the next line went out is taken for that line's
    answer (nothing tells them apart); the move that line asked for never happens, and move_to
    says so from a status report instead of reporting success."""
    with grbl_stage(grbl_emulator) as stage:
        homed(stage)
        grbl_emulator.duplicate_replies(1, after=0.25)
        grbl_emulator.inject_error(33, match="X5")
        stage.move_to([0.002, 0.0, 0.0], wait=False)  # the next line goes out before the copy
        with pytest.raises(StageMoveError, match="did not get there"):
            stage.move_to([0.005, 0.0, 0.0])
        assert stage.position()[0] == pytest.approx(0.002, abs=1e-5)


# -- GRBL: alarms (item 8) -------------------------------------------------------------------
def _raw(emulator: GrblEmulator) -> serial.Serial:
    return serial.serial_for_url(emulator.path, baudrate=115200, timeout=0.3)


def _lines(port: serial.Serial) -> list[str]:
    return [line.decode().strip() for line in port.readlines()]


def test_grbl_emulator_refuses_everything_but_a_reset_after_a_limit_alarm():
    emulator = GrblEmulator(reset_on_open=False)
    emulator.start()
    port = _raw(emulator)
    try:
        port.write(b"$H\n")
        assert "ok" in _lines(port)
        emulator.trigger_alarm(1)
        assert _lines(port) == ["ALARM:1", "[MSG:Reset to continue]"]
        port.write(b"$H\n?")
        assert _lines(port) == []  # no ok, no status report: locked
        port.write(grbl.SOFT_RESET)
        assert _lines(port) == ["Grbl 1.1h ['$' for help]", "[MSG:'$H'|'$X' to unlock]"]
        port.write(b"?")
        assert _lines(port)[0].startswith("<Alarm|")
        port.write(b"$H\n")
        assert "ok" in _lines(port)
    finally:
        port.close()
        emulator.close()


@pytest.mark.parametrize("code, name", [(1, "hard limit"), (2, "soft limit")])
def test_grbl_home_recovers_from_a_limit_alarm_by_a_soft_reset(grbl_emulator, code, name):
    with grbl_stage(grbl_emulator) as stage:
        homed(stage)
        grbl_emulator.trigger_alarm(code)
        with pytest.raises(grbl.GrblAlarmError, match=name):
            stage.move_to([0.001, 0.0, 0.0])
        with pytest.raises(grbl.GrblAlarmError, match="soft reset"):
            stage.read()  # Grbl answers no status report: said at once, not after a timeout
        stage.home()
        assert grbl_emulator.soft_resets == 1
        assert stage.read().is_homed
        stage.move_to([0.002, 0.0, 0.0])
        assert stage.position()[0] == pytest.approx(0.002, abs=1e-5)


def test_grbl_soft_limit_from_a_move_then_home_recovers(grbl_emulator):
    with grbl_stage(grbl_emulator, upper=(0.09, 0.09, 0.09)) as stage:
        homed(stage)
        with pytest.raises(grbl.GrblAlarmError, match="soft limit"):
            stage.move_to([0.08, 0.0, 0.0])
        stage.home()
        assert stage.read().is_homed


def test_grbl_failed_homing_after_recovery_needs_a_person(grbl_emulator):
    with grbl_stage(grbl_emulator) as stage:
        homed(stage)
        grbl_emulator.trigger_alarm(1)
        grbl_emulator.fail_next_homing(9)
        with pytest.raises(grbl.GrblHomingError, match="a person must check") as info:
            stage.home()
        assert info.value.code == 9
        stage.home()  # once the person has fixed it
        assert stage.read().is_homed


# -- GRBL: stop (item 9) ---------------------------------------------------------------------
def test_grbl_stop_is_a_feed_hold_then_a_reset_keeping_the_position(grbl_emulator):
    with grbl_stage(grbl_emulator) as stage:
        homed(stage)
        stage.move_to([0.04, 0.0, 0.0], wait=False)
        stage.stop()
        assert grbl_emulator.feed_holds == 1 and grbl_emulator.soft_resets == 1
        state = stage.read()
        assert state.is_idle and state.is_homed and 0.0 < state.position[0] < 0.04
        assert not grbl_emulator.axes.is_busy(1e18)  # the rest of the move is gone
        stage.move_to([0.001, 0.0, 0.0])
        assert stage.position()[0] == pytest.approx(0.001, abs=1e-5)


def test_grbl_stop_at_rest_sends_no_reset(grbl_emulator):
    with grbl_stage(grbl_emulator) as stage:
        homed(stage)
        stage.stop()
        assert grbl_emulator.soft_resets == 0


def test_grbl_close_stops_the_gantry():
    emulator = GrblEmulator(speed=SPEED, reset_on_open=False)
    emulator.start()
    try:
        stage = homed(grbl_stage(emulator).connect())
        stage.move_to([0.04, 0.0, 0.0], wait=False)
        stage.close()
        assert not emulator.axes.is_busy(1e18) and emulator.axes.target[0] < 0.04
    finally:
        emulator.close()


# -- Zaber (item 9) --------------------------------------------------------------------------
def test_zaber_rejected_axis_stops_every_axis_and_sends_no_later_one(zaber_emulator):
    with zaber_stage(zaber_emulator) as stage:
        homed(stage)
        zaber_emulator.reject_moves(1, "BADDATA")
        with pytest.raises(zaber.ZaberRejectedError, match="BADDATA"):
            stage.move_to([0.004, 0.004, 0.004])
        assert zaber_emulator.stops_received == [1, 1, 1]
        assert not zaber_emulator.axes.is_busy(1e18)
        assert zaber_emulator.axes.target[2] == 0.0  # z's move was never sent
        assert zaber_emulator.axes.target[0] < 0.004  # x was stopped on its way


def test_zaber_target_outside_a_device_travel_sends_nothing(zaber_emulator):
    with zaber_stage(zaber_emulator, upper=(0.09, 0.09, 0.09)) as stage:  # wider than the 50 mm travel
        homed(stage)
        received = zaber_emulator.lines_received
        with pytest.raises(SafetyLimitError, match="y target .* outside the device's travel"):
            stage.move_to([0.01, 0.07, 0.01])
        assert zaber_emulator.lines_received == received


def test_zaber_stop_halts_every_axis(zaber_emulator):
    with zaber_stage(zaber_emulator) as stage:
        homed(stage)
        stage.move_to([0.04, 0.03, 0.02], wait=False)
        stage.stop()
        assert zaber_emulator.stops_received == [1, 1, 1]
        position = stage.position()
        assert stage.is_idle() and np.all(position < [0.04, 0.03, 0.02])


def test_zaber_close_stops_every_axis(zaber_emulator):
    stage = homed(zaber_stage(zaber_emulator).connect())
    stage.move_to([0.04, 0.03, 0.02], wait=False)
    stage.close()
    assert zaber_emulator.stops_received == [1, 1, 1] and not zaber_emulator.axes.is_busy(1e18)


def test_zaber_late_and_duplicated_replies_are_matched_by_id(zaber_emulator):
    with zaber_stage(zaber_emulator) as stage:
        homed(stage)
        stage.move_to([0.002, 0.002, 0.002])
        zaber_emulator.delay_replies(0.5)
        with pytest.raises(DeviceTimeoutError):
            stage.read()
        zaber_emulator.duplicate_replies(3)
        stage.move_to([0.003, 0.001, 0.002])
        assert np.allclose(stage.position(), [0.003, 0.001, 0.002], atol=1e-6)


# -- both protocols -------------------------------------------------------------------------
HOSTILE = {
    "grbl": b"\xff\xfe\x00garbage\r\nerror:\xc2\xb2\r\nALARM:" + b"9" * 5000
            + b"\r\n<Idle|MPos:1e999,0,0>\r\n<Run|MPos:" + b"1" * 5000 + b",0,0>\r\n",
    "zaber": b"@01 1 5 OK IDLE -- " + b"9" * 400 + b"\r\n@\xff\xfe\x00\r\n"
             + "@01 1 ² OK IDLE -- 0\r\n#01 0 ".encode() + b"x" * 5000 + b"\r\n",
}


@pytest.fixture(params=["grbl", "zaber"])
def emulated(request):
    """(emulator, a factory of stages on it), for each protocol."""
    grbl_protocol = request.param == "grbl"
    emulator = GrblEmulator(speed=SPEED) if grbl_protocol else ZaberEmulator(speed=SPEED)
    make = functools.partial(grbl_stage if grbl_protocol else zaber_stage, emulator)
    yield from ((request.param, running_emulator, make) for running_emulator in running(emulator))


def test_hostile_bytes_are_skipped(emulated):
    protocol, emulator, make = emulated
    with make() as stage:
        homed(stage)
        emulator.send_raw(HOSTILE[protocol])
        assert stage.read().position.shape == (3,)
        stage.move_to([0.001, 0.001, 0.001])
        assert np.allclose(stage.position(), 0.001, atol=1e-5)


def test_conformance_kit_with_stops(emulated):
    _, _, make = emulated
    assert len(check_stage(make)) == len(CHECKS)


# -- a rig file sets axes, microsteps and limits (item 10) -----------------------------------
def test_three_axis_zaber_controller_from_a_rig_file_passes_the_kit(tmp_path, capsys):
    microsteps = (0.49609375e-6, 0.1e-6, 0.047625e-6)
    emulator = ZaberEmulator(speed=SPEED, one_controller=True, microstep=microsteps)
    emulator.start()
    rig = tmp_path / "rig.json"
    rig.write_text(json.dumps({"name": "bench", "stage": {
        "backend": "xyz_stage", "protocol": "zaber", "port": emulator.path, "reply_timeout": 0.3,
        "zaber_axes": [[1, 1], [1, 2], [1, 3]], "zaber_microstep": list(microsteps),
        "lower": [0.0, 0.0, 0.0], "upper": [0.03, 0.02, 0.01], "max_speed": SPEED}}))
    try:
        config = parse_rig_config(rig).device_config("stage")
        assert isinstance(config, XyzSerialStageConfig)
        assert config.zaber_axes == ((1, 1), (1, 2), (1, 3)) and config.microsteps == microsteps
        assert config.upper == (0.03, 0.02, 0.01)

        assert main(["check", "stage", "--rig", str(rig), "--allow-motion"]) == 0  # the whole kit
        assert f"ok  {CHECKS[-1].__name__}" in capsys.readouterr().out
        with build_device("stage", "stage", config) as stage:
            homed(stage)
            stage.move_to([0.003, 0.002, 0.001])
            steps = emulator.axes.position(1e18) / emulator.microsteps
            assert np.allclose(steps, np.rint(np.array([0.003, 0.002, 0.001]) / microsteps))
    finally:
        emulator.close()


def test_three_axis_controller_with_single_axis_defaults_fails_clearly(tmp_path):
    """The old default addresses (three single-axis devices) on a 3-axis controller: a timeout
    naming the device, not a hang."""
    emulator = ZaberEmulator(one_controller=True)
    emulator.start()
    try:
        with pytest.raises(DeviceTimeoutError, match="device 2 axis 1"):
            zaber_stage(emulator).connect()
    finally:
        emulator.close()


# -- the Stage base: success only for moves that happened ------------------------------------
class _MovesHalfway(FakeStage):
    def _move_to(self, position: np.ndarray) -> None:
        self._p = np.array(position) / 2


class _NeverHomes(FakeStage):
    def _home(self) -> None:
        pass


def test_move_that_ends_elsewhere_raises():
    with _MovesHalfway() as stage:
        stage.activate()
        stage.home()
        with pytest.raises(StageMoveError, match="did not get there") as info:
            stage.move_to([0.01, 0.0, 0.0])
        assert info.value.reached[0] == pytest.approx(0.005)


def test_homing_that_does_not_home_raises():
    with _NeverHomes() as stage:
        stage.activate()
        with pytest.raises(StageMoveError, match="not homed"):
            stage.home()


def test_grbl_unlock_after_a_soft_limit_alarm_resets_then_unlocks(grbl_emulator):
    with grbl_stage(grbl_emulator, upper=(0.09, 0.09, 0.09)) as stage:
        homed(stage)
        with pytest.raises(grbl.GrblAlarmError, match="soft limit"):
            stage.move_to([0.08, 0.0, 0.0])
        stage.client.unlock()  # type: ignore[union-attr]
        assert grbl_emulator.soft_resets == 1 and not stage.read().is_homed
        stage.move_to([0.001, 0.0, 0.0])
        assert stage.position()[0] == pytest.approx(0.001, abs=1e-5)
