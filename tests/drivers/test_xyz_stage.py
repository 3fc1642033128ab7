"""XyzSerialStage against the Zaber and GRBL pty emulators: moves, errors, faults (the kit and
issue 38's faults: test_xyz_stage_faults.py)."""

from __future__ import annotations

import numpy as np
import pytest

from handsdk.backends import RigResources, backend_class
from handsdk.drivers.xyz_stage import grbl, zaber
from handsdk.drivers.xyz_stage.config import XyzSerialStageConfig
from handsdk.drivers.xyz_stage.driver import XyzSerialStage
from handsdk.interfaces import DeviceFaultError, DeviceNotFoundError, DeviceTimeoutError, SafetyLimitError
from handsdk.sim.emulators.xyz_stage import GrblEmulator, ZaberEmulator


@pytest.fixture
def zaber_emulator():
    emulator = ZaberEmulator(speed=0.1)
    emulator.start()
    yield emulator
    emulator.close()


@pytest.fixture
def grbl_emulator():
    emulator = GrblEmulator(speed=0.1)
    emulator.start()
    yield emulator
    emulator.close()


def zaber_stage(emulator: ZaberEmulator, **kw) -> XyzSerialStage:
    return XyzSerialStage("stage", XyzSerialStageConfig(protocol="zaber", port=emulator.path,
                                                        reply_timeout=0.3, **kw))


def grbl_stage(emulator: GrblEmulator, **kw) -> XyzSerialStage:
    return XyzSerialStage("stage", XyzSerialStageConfig(protocol="grbl", port=emulator.path,
                                                        reply_timeout=0.3, grbl_boot_timeout=0.5, **kw))


# -- Zaber -----------------------------------------------------------------------------------
def test_zaber_home_and_move_in_microsteps(zaber_emulator):
    with zaber_stage(zaber_emulator) as stage:
        assert not stage.read().is_homed  # WR until homed
        stage.activate()
        stage.home()
        assert stage.read().is_homed
        stage.move_to([0.001, 0.0025, 0.0001])
        steps = zaber_emulator.axes.position(1e12) / zaber_emulator.microstep
        assert np.allclose(steps, np.rint(np.array([0.001, 0.0025, 0.0001]) / 0.49609375e-6))
        assert np.allclose(stage.position(), [0.001, 0.0025, 0.0001], atol=1e-6)


def test_zaber_one_controller_three_axes():
    emulator = ZaberEmulator(speed=0.1, one_controller=True)
    emulator.start()
    try:
        with zaber_stage(emulator, zaber_axes=((1, 1), (1, 2), (1, 3))) as stage:
            stage.activate()
            stage.home()
            stage.move_to([0.003, 0.002, 0.001])
            assert np.allclose(stage.position(), [0.003, 0.002, 0.001], atol=1e-6)
    finally:
        emulator.close()


def test_zaber_rejection_is_typed(zaber_emulator):
    with zaber_stage(zaber_emulator) as stage:
        stage.activate()
        zaber_emulator.reject_next()
        with pytest.raises(zaber.ZaberRejectedError, match="BADCOMMAND"):
            stage.home()


def test_zaber_fault_flag_is_a_device_fault(zaber_emulator):
    with zaber_stage(zaber_emulator) as stage:
        zaber_emulator.inject_flag(1, "FS")
        with pytest.raises(DeviceFaultError, match="stalled"):
            stage.read()


def test_zaber_lost_reply_is_a_timeout(zaber_emulator):
    with zaber_stage(zaber_emulator) as stage:
        zaber_emulator.drop_replies(1)
        with pytest.raises(DeviceTimeoutError, match="no reply"):
            stage.read()
        assert stage.read().position.shape == (3,)  # the next request is answered


def test_zaber_garbage_lines_and_alerts_are_skipped():
    emulator = ZaberEmulator(speed=0.1, alerts=True)
    emulator.start()
    try:
        with zaber_stage(emulator) as stage:
            stage.activate()
            stage.home()
            emulator.send_garbage()
            stage.move_to([0.002, 0.002, 0.002])
            assert np.allclose(stage.position(), 0.002, atol=1e-6)
    finally:
        emulator.close()


def test_zaber_checksums(zaber_emulator):
    with zaber_stage(zaber_emulator, zaber_checksums=True) as stage:
        assert stage.read().position.shape == (3,)


def test_nothing_answering_is_a_timeout(tmp_path):
    from handsdk.sim.emulators._pty import PtyDevice

    silent = PtyDevice()
    try:
        with pytest.raises(DeviceTimeoutError):
            zaber_stage(silent).connect()  # type: ignore[arg-type]
    finally:
        silent.close()


def test_soft_limits_refuse_before_sending(zaber_emulator):
    with zaber_stage(zaber_emulator) as stage:
        stage.activate()
        received = zaber_emulator.lines_received
        with pytest.raises(SafetyLimitError):
            stage.move_to([0.06, 0.0, 0.0])
        assert zaber_emulator.lines_received == received


# -- GRBL ------------------------------------------------------------------------------------
def test_grbl_boots_in_alarm_until_homed(grbl_emulator):
    with grbl_stage(grbl_emulator) as stage:
        stage.activate()
        with pytest.raises(grbl.GrblAlarmError, match="Alarm"):
            stage.move_to([0.001, 0.0, 0.0])
        stage.home()
        assert stage.read().is_homed
        stage.move_to([0.001, 0.002, 0.0005])
        assert np.allclose(stage.position(), [0.001, 0.002, 0.0005], atol=1e-6)
        assert grbl_emulator.overruns == 0


def test_grbl_unlock_instead_of_homing(grbl_emulator):
    with grbl_stage(grbl_emulator, grbl_unlock=True) as stage:
        stage.activate()
        stage.move_to([0.001, 0.0, 0.0])
        assert not stage.read().is_homed


def test_grbl_error_reply_is_typed(grbl_emulator):
    with grbl_stage(grbl_emulator) as stage:
        stage.activate()
        stage.home()
        grbl_emulator.inject_error(33)
        with pytest.raises(grbl.GrblError, match="invalid motion target") as info:
            stage.move_to([0.001, 0.0, 0.0])
        assert info.value.code == 33


def test_grbl_homing_disabled_is_error_5():
    emulator = GrblEmulator(homing_enabled=False)
    emulator.start()
    try:
        with grbl_stage(emulator) as stage:
            stage.activate()
            with pytest.raises(grbl.GrblError, match="homing is not enabled"):
                stage.home()
    finally:
        emulator.close()


def test_grbl_alarm_mid_run_is_a_fault(grbl_emulator):
    with grbl_stage(grbl_emulator) as stage:
        stage.activate()
        stage.home()
        grbl_emulator.trigger_alarm(1)
        with pytest.raises(grbl.GrblAlarmError, match="hard limit"):
            stage.move_to([0.001, 0.0, 0.0])


def test_grbl_emulator_soft_limit_alarm(grbl_emulator):
    # the driver's own limits are wider than the machine's travel here, so Grbl must refuse
    with grbl_stage(grbl_emulator, upper=(0.09, 0.09, 0.09)) as stage:
        stage.activate()
        stage.home()
        with pytest.raises(grbl.GrblAlarmError, match="soft limit"):
            stage.move_to([0.08, 0.0, 0.0])


def test_grbl_lost_reply_is_a_timeout(grbl_emulator):
    with grbl_stage(grbl_emulator) as stage:
        stage.activate()
        stage.home()
        grbl_emulator.drop_replies(1)
        with pytest.raises(DeviceTimeoutError, match="lost or late reply"):
            stage.move_to([0.001, 0.0, 0.0], wait=False)


def test_grbl_replug_reboots_and_loses_homing(grbl_emulator):
    with grbl_stage(grbl_emulator) as stage:
        stage.activate()
        stage.home()
        grbl_emulator.unplug()
        grbl_emulator.replug()
        with pytest.raises((DeviceTimeoutError, grbl.GrblAlarmError)):
            for _ in range(3):  # the first call may hit the dead port; then Alarm after reboot
                stage.move_to([0.001, 0.0, 0.0])


def test_not_grbl_is_not_found():
    emulator = ZaberEmulator()
    emulator.start()
    try:
        with pytest.raises(DeviceNotFoundError, match="no Grbl welcome"):
            grbl_stage(emulator).connect()  # type: ignore[arg-type]
    finally:
        emulator.close()


def test_registered_and_built_from_config(zaber_emulator):
    cls = backend_class("stage", "xyz_stage")
    config = XyzSerialStageConfig(protocol="zaber", port=zaber_emulator.path)
    with cls.from_config("stage", config, RigResources(config=None)) as stage:
        assert stage.position().shape == (3,)


def test_config_validation():
    with pytest.raises(ValueError, match="lower"):
        XyzSerialStageConfig(protocol="zaber", port="x", lower=(0.1, 0, 0), upper=(0.05, 0.05, 0.05))
    with pytest.raises(ValueError):
        XyzSerialStageConfig(protocol="zaber", port="x", resolution=1e-3)  # coarser than 0.1 mm
    with pytest.raises(ValueError):
        XyzSerialStageConfig(protocol="sigma", port="x")


def test_grbl_reset_when_the_port_opens(grbl_emulator):
    with grbl_stage(grbl_emulator) as stage:
        assert grbl_emulator.resets_on_open == 1  # the driver waited for the reboot's welcome line
        stage.activate()
        stage.home()
        stage.move_to([0.002, 0.0, 0.0])
    with grbl_stage(grbl_emulator) as stage:  # reopening reboots: position and homing lost again
        assert grbl_emulator.resets_on_open == 2
        assert not stage.read().is_homed
        stage.activate()
        with pytest.raises(grbl.GrblAlarmError):
            stage.move_to([0.002, 0.0, 0.0])


def test_grbl_without_reset_on_open_gets_a_soft_reset():
    emulator = GrblEmulator(reset_on_open=False)
    emulator.start()
    try:
        with grbl_stage(emulator) as stage:
            assert emulator.resets_on_open == 0
            stage.activate()
            stage.home()
            assert stage.read().is_homed
    finally:
        emulator.close()


def test_grbl_emulator_overruns_a_host_that_does_not_wait():
    import serial

    emulator = GrblEmulator(reset_on_open=False, homing_enabled=False)
    emulator.start()
    port = serial.serial_for_url(emulator.path, baudrate=115200, timeout=0.5)
    try:
        port.write(b"G91 G0 X0.1\n" * 40)  # 480 bytes at once, no waiting for ok (grbl/grbl #978)
        port.read(2000)
    finally:
        port.close()
        emulator.close()
    assert emulator.overruns > 0
