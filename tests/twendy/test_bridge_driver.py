"""The twendy-bridge driver in the loop with its MuJoCo-backed emulator: kits, safety, faults."""

import time

import numpy as np
import pytest

from handsdk.drivers.twendy_bridge import HandInUseError, TwendyBridgeConfig, TwendyBridgeHand
from handsdk.interfaces import DeviceFaultError, DeviceNotFoundError, DeviceTimeoutError, JointTarget
from handsdk.rig import Rig
from handsdk.sim.emulators.twendy_bridge import TwendyBridgeEmulator
from handsdk.sim.twendy_world import TwendySimConfig, TwendyWorld
from handsdk.testing import check_force_torque, check_hand, check_tactile_array


@pytest.fixture
def emulator():
    # Watchdogs at half a second both ways: a loaded CI machine may stall a thread for 100 ms.
    emu = TwendyBridgeEmulator(world=TwendyWorld(TwendySimConfig(noise=False)), watchdog_s=0.5).start()
    yield emu
    emu.close()


def _hand(emu, **kwargs):
    host, port = emu.address
    return TwendyBridgeHand("hand", TwendyBridgeConfig(host=host, port=port, **{"state_timeout_s": 0.5, **kwargs}))


def _wait_until(condition, timeout=2.0):
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.005)
    return True


def bridge_rig_config(emu):
    host, port = emu.address
    where = {"host": host, "port": port}
    return {"backend": "twendy_bridge", "hand": {**where, "state_timeout_s": 0.5}, "tactile": {"skin": where},
            "force_torque": {"index": {**where, "fingertip": "index"}, "thumb": {**where, "fingertip": "thumb"}}}


def test_kits_pass_over_the_bridge(emulator):
    with Rig.from_config(bridge_rig_config(emulator)) as rig:
        report = check_hand(rig.hand)
        assert report.passed, str(report)
        check_tactile_array(lambda: rig.tactile["skin"])
        check_force_torque(lambda: rig.force_torque["index"])
    assert not emulator.enabled


def test_the_hand_moves_and_close_stops_the_servo(emulator):
    hand = _hand(emulator)
    with hand:
        hand.activate()
        assert _wait_until(lambda: emulator.enabled)
        target = np.array(hand.read().positions)
        target[1] += 0.2
        for _ in range(60):
            hand.command(JointTarget(target))
            time.sleep(0.01)
        assert hand.read().positions[1] == pytest.approx(target[1], abs=0.05)
        assert hand.read().joint_angles.shape == (16,)
    assert _wait_until(lambda: not emulator.enabled)


def test_a_second_host_is_refused(emulator):
    first = _hand(emulator)
    with first:
        with pytest.raises(HandInUseError):
            _hand(emulator).connect()
        assert first.read().positions.shape == (13,)


def test_nothing_listening_is_device_not_found():
    with pytest.raises(DeviceNotFoundError):
        TwendyBridgeHand("hand", TwendyBridgeConfig(port=9, connect_timeout_s=0.2)).connect()


def test_dropped_and_late_states_are_tolerated_and_counted(emulator):
    emulator.faults.drop_probability = 0.3
    emulator.faults.late_probability = 0.3
    hand = _hand(emulator)
    with hand:
        for _ in range(50):
            hand.read()
            time.sleep(0.01)
        assert hand.link.counters.late > 0
        assert hand.fault is None


@pytest.mark.parametrize("fault, error", [("garbage", DeviceFaultError), ("disconnect", DeviceTimeoutError),
                                          ("over_limit", DeviceFaultError)])
def test_every_fault_ends_in_a_typed_error_and_the_hand_stopped(emulator, fault, error):
    hand = _hand(emulator)
    with hand:
        hand.activate()
        assert _wait_until(lambda: emulator.enabled)
        if fault == "garbage":
            emulator.faults.garbage_probability = 1.0
        else:
            setattr(emulator.faults, fault, True)
        with pytest.raises(error):
            for _ in range(200):
                hand.command(JointTarget(hand.read().positions))
                time.sleep(0.01)
        assert _wait_until(lambda: not emulator.enabled)  # stopped: by the driver, or the watchdog


def test_an_over_limit_target_is_clamped_before_it_leaves(emulator):
    hand = _hand(emulator)
    with hand:
        hand.activate()
        sent = hand.command(JointTarget(np.full(13, 50.0)))
        assert np.all(sent.positions <= hand.spec.upper)
        time.sleep(0.05)
        assert emulator.refused == 0 and emulator.enabled


def test_handsdk_emulate_twendy_serves_the_driver():
    import socket
    import subprocess
    import sys

    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    probe.bind(("127.0.0.1", 0))
    port = probe.getsockname()[1]
    probe.close()
    proc = subprocess.Popen([sys.executable, "-c", "from handsdk.cli import main; main()", "emulate", "twendy",
                             "--port", str(port), "--duration-s", "20"], stdout=subprocess.PIPE, text=True)
    try:
        assert "udp://127.0.0.1" in proc.stdout.readline()
        hand = TwendyBridgeHand("hand", TwendyBridgeConfig(port=port, connect_timeout_s=5.0))
        with hand:
            assert hand.read().spring_displacements.shape == (6,)
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def test_an_exception_inside_with_stops_the_servo(emulator):
    hand = _hand(emulator)
    with pytest.raises(KeyError), hand:
        hand.activate()
        assert _wait_until(lambda: emulator.enabled)
        raise KeyError("the application failed")
    assert _wait_until(lambda: not emulator.enabled)


def test_a_silent_host_is_stopped_by_the_controller_watchdog(emulator):
    hand = _hand(emulator)
    with hand:
        hand.activate()
        assert _wait_until(lambda: emulator.enabled)
        hand.link._running = False  # the host process hangs: no commands, no heartbeats
        assert _wait_until(lambda: not emulator.enabled)
