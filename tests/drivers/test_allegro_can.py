"""AllegroCanHand against the firmware emulator on python-can's virtual bus.

Every fault of the issue (items 3 and 4) has a test here; the emulator's own behaviour is tested
in tests/emulators/test_allegro_can_emulator.py.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import can
import numpy as np
import pytest
from allegro_can_helpers import FlakyBus, fresh_channel, make_pair, wait_until

from handsdk.backends import backend_class
from handsdk.config import parse_rig_config
from handsdk.drivers import _can
from handsdk.drivers.allegro_can import AllegroCanConfig, AllegroCanHand, HandInUseError
from handsdk.drivers.allegro_can import protocol as p
from handsdk.drivers.allegro_can.gravity import GravityModel
from handsdk.hands import allegro
from handsdk.interfaces import (
    ConfigurationError,
    DeviceFaultError,
    DeviceNotFoundError,
    JointTarget,
    NotActiveError,
    SafetyLimitError,
)
from handsdk.sim.emulators.allegro_can import AllegroCanEmulator, StaticPlant

HOME_Q = p.counts_to_radians(p.radians_to_counts(allegro.HOME))


@pytest.fixture
def pair():
    emulator, hand = make_pair()
    yield emulator, hand
    hand.close()
    emulator.close()


def active(pair):
    emulator, hand = pair
    hand.connect().activate()
    return emulator, hand


# -- lifecycle ---------------------------------------------------------------------------------------
def test_connect_reads_identity_configures_and_streams(pair) -> None:
    emulator, hand = pair
    hand.connect()
    assert hand.diagnostics.serial == "SAH040EMU00001"
    assert hand.diagnostics.info is not None and not hand.diagnostics.info.is_left
    assert wait_until(lambda: emulator.position_period_ms == 3 and emulator.temperature_period_ms == 500)
    assert not emulator.is_servo_on
    state = hand.read()
    np.testing.assert_allclose(state.positions, HOME_Q)
    assert state.age >= 0 and state.torques is not None and not state.torques.any()


def test_activate_servo_on_and_torques_flow(pair) -> None:
    emulator, _hand = active(pair)
    assert wait_until(lambda: emulator.is_servo_on)
    start = emulator.torque_frames
    assert wait_until(lambda: emulator.torque_frames >= start + 40)


def test_deactivate_and_close_zero_torques_servo_off(pair) -> None:
    emulator, hand = active(pair)
    q = np.array(allegro.HOME)
    q[1] += 0.04
    hand.command(JointTarget(q))
    assert wait_until(lambda: emulator.pwm[1] > 0)
    hand.deactivate()
    assert wait_until(lambda: not emulator.is_servo_on and not emulator.pwm.any())
    with pytest.raises(NotActiveError):
        hand.command(JointTarget(q))
    hand.close()
    assert wait_until(lambda: emulator.position_period_ms == 0)
    hand.close()  # twice is fine


def test_exception_in_with_block_servo_off() -> None:
    emulator, hand = make_pair()
    with pytest.raises(RuntimeError, match="boom"):
        with hand:
            hand.activate()
            assert wait_until(lambda: emulator.is_servo_on)
            raise RuntimeError("boom")
    assert wait_until(lambda: not emulator.is_servo_on and emulator.position_period_ms == 0)
    emulator.close()


def test_side_mismatch_refused_and_bus_released() -> None:
    emulator, hand = make_pair(emulator_kwargs={"side": "left"})
    with pytest.raises(ConfigurationError, match="left"):
        hand.connect()
    assert hand._bus is None
    left = AllegroCanHand("hand", hand.config.model_copy(update={"side": "left"}))
    with left:
        assert left.diagnostics.info is not None and left.diagnostics.info.is_left
    emulator.close()


def test_no_hand_is_a_clear_error() -> None:
    cfg = AllegroCanConfig(interface="virtual", channel=fresh_channel(), connect_timeout_s=0.05,
                           foreign_listen_s=0.0)
    with pytest.raises(DeviceNotFoundError, match="no reply to HAND_INFO"):
        AllegroCanHand("hand", cfg).connect()


def test_bad_interface_is_a_clear_error() -> None:
    cfg = AllegroCanConfig(interface="no-such-interface", channel="x")
    with pytest.raises(DeviceNotFoundError, match="cannot open CAN bus"):
        AllegroCanHand("hand", cfg).connect()


def test_refuses_a_hand_another_host_drives() -> None:
    emulator, hand = make_pair()
    other = can.Bus(interface="virtual", channel=hand.config.channel)
    task = other.send_periodic(_can.to_message(p.set_torque(0, [10, 0, 0, 0])), 0.003)
    try:
        hand = AllegroCanHand("hand", hand.config.model_copy(update={"foreign_listen_s": 0.05}))
        with pytest.raises(HandInUseError, match="another host"):
            hand.connect()
    finally:
        task.stop()
        other.shutdown()
        emulator.close()


def test_stale_frames_are_drained() -> None:
    channel = fresh_channel()
    bus = can.Bus(interface="virtual", channel=channel)
    junk = can.Bus(interface="virtual", channel=channel)
    for _ in range(50):  # stale garbage queued before connect: wrong-DLC positions
        junk.send(_can.to_message(p.RawFrame(0x080, bytes(6))))
    emulator = AllegroCanEmulator(channel=channel, plant=StaticPlant()).start()
    cfg = AllegroCanConfig(interface="virtual", channel=channel, foreign_listen_s=0.0)
    with AllegroCanHand("hand", cfg, bus=bus) as hand:
        assert hand.diagnostics.protocol_errors == 0
    junk.shutdown()
    bus.shutdown()
    emulator.close()


# -- commands and safety -----------------------------------------------------------------------------
def test_command_returns_clamped_target_and_pd_sign(pair) -> None:
    emulator, hand = active(pair)
    wild = np.array(allegro.UPPER) + 1.0
    sent = hand.command(JointTarget(wild))
    assert np.all(sent.positions <= allegro.UPPER + 1e-12)
    assert np.all(np.abs(sent.positions - HOME_Q) <= hand.spec.max_step + 1e-9)
    assert wait_until(lambda: bool(np.all(emulator.pwm[sent.positions > HOME_Q + 1e-6] > 0)))


def test_torques_clamped_to_published_per_joint_limits() -> None:
    emulator, hand = make_pair(torque_scale=0.5, max_step=1.0)
    with hand:
        hand.activate()
        hand.command(JointTarget(allegro.UPPER))  # StaticPlant never moves: the error persists
        limit = np.floor(allegro.PWM_LIMIT * 0.5)
        moving = allegro.UPPER - HOME_Q > 0.3
        assert wait_until(lambda: np.array_equal(emulator.pwm[moving], limit[moving]))
        assert np.all(np.abs(emulator.pwm) <= limit)
        assert np.all(np.abs(hand.read().torques) <= hand.spec.torque_limits + 1e-9)
    emulator.close()


@pytest.mark.parametrize("bad", [np.full(16, np.nan), np.full(16, np.inf), np.zeros(15), np.zeros((4, 4))])
def test_bad_commands_rejected_nothing_sent(pair, bad) -> None:
    _emulator, hand = active(pair)
    before = hand.last_sent
    target_before = hand._target.copy()
    with pytest.raises(SafetyLimitError):
        hand.command(JointTarget(bad))
    assert hand.last_sent is before
    np.testing.assert_array_equal(hand._target, target_before)


def test_command_before_activate(pair) -> None:
    _, hand = pair
    hand.connect()
    with pytest.raises(NotActiveError):
        hand.command(JointTarget(allegro.HOME))


def test_command_watchdog_holds_last_target() -> None:
    emulator, hand = make_pair(command_timeout_s=0.03)
    with hand:
        hand.activate()
        q = np.array(allegro.HOME)
        q[5] += 0.04
        hand.command(JointTarget(q))
        assert wait_until(lambda: hand.diagnostics.is_holding)
        assert hand.fault is None and emulator.pwm[5] > 0  # still servoing to the last target
        hand.command(JointTarget(q))
        assert not hand.diagnostics.is_holding
    emulator.close()


def test_gravity_compensation_feeds_the_model_torques() -> None:
    emulator, hand = make_pair(gravity_compensation=True)
    with hand:
        hand.activate()  # target = measured posture: the PD term is zero, what is left is gravity
        expected = p.duty_to_pwm(GravityModel().duty(HOME_Q))
        assert np.abs(expected).max() > 10
        assert wait_until(lambda: np.abs(emulator.pwm - expected).max() <= 1)
    emulator.close()


def test_gravity_compensation_left_hand_refused() -> None:
    emulator, hand = make_pair(gravity_compensation=True, side="left",
                               emulator_kwargs={"side": "left"})
    with pytest.raises(ConfigurationError, match="right-hand model"):
        hand.connect()
    emulator.close()


# -- watchdogs and faults ----------------------------------------------------------------------------
def test_silence_faults_and_zeroes_torques(pair) -> None:
    emulator, hand = active(pair)
    hand.command(JointTarget(HOME_Q + np.r_[0, 0.04, np.zeros(14)]))
    assert wait_until(lambda: emulator.pwm[1] > 0)
    emulator.faults.silent = True
    assert wait_until(lambda: hand.fault is not None)
    assert "silent hand" in hand.fault
    assert wait_until(lambda: not emulator.is_servo_on and not emulator.pwm.any())
    with pytest.raises(DeviceFaultError):
        hand.command(JointTarget(HOME_Q))
    # Recovery: the stream comes back, the application clears the fault and re-activates.
    emulator.faults.silent = False
    hand.deactivate()
    assert hand.wait_cycle()
    hand.clear_fault()
    hand.activate()
    assert wait_until(lambda: emulator.is_servo_on)


@pytest.mark.parametrize(("fault", "words"), [("over_temperature", "high-temperature"),
                                             ("internal_fault", "internal-communication")])
def test_status_bits_fault_the_hand(fault: str, words: str) -> None:
    emulator, hand = make_pair(info_poll_s=0.01)
    with hand:
        hand.activate()
        setattr(emulator.faults, fault, True)
        assert wait_until(lambda: hand.fault is not None)
        assert words in hand.fault
        assert wait_until(lambda: not emulator.is_servo_on)
    emulator.close()


@pytest.mark.parametrize("layout", ["int32", "per_joint"])
def test_temperature_stream_both_layouts_and_limit(layout: str) -> None:
    emulator, hand = make_pair(temperature_period_ms=9, temperature_layout=layout,
                               max_temperature_c=60.0, emulator_kwargs={"temperature_layout": layout})
    with hand:
        hand.activate()
        assert wait_until(lambda: len(hand.diagnostics.temperatures_c) == 4)
        width = 1 if layout == "int32" else 4
        assert all(len(v) == width for v in hand.diagnostics.temperatures_c.values())
        assert hand.fault is None
        emulator.thermal.joints_c[6] = 65.0  # below the firmware's own bit, above our limit
        assert wait_until(lambda: hand.fault is not None)
        assert "temperature" in hand.fault
    emulator.close()


def test_sustained_torque_heats_until_the_bit_trips() -> None:
    emulator, hand = make_pair(info_poll_s=0.01, max_step=1.0, max_temperature_c=200.0)
    emulator.thermal.heating_c_per_s = 20000.0  # minutes of stall compressed into a moment
    with hand:
        hand.activate()
        hand.command(JointTarget(allegro.UPPER))
        assert wait_until(lambda: hand.fault is not None)
        assert "high-temperature" in hand.fault
    emulator.close()


@pytest.mark.parametrize("faults", [
    {"drop_probability": 0.2}, {"duplicate_probability": 0.3}, {"late_probability": 0.3},
    {"wrong_dlc_probability": 0.2}, {"unknown_id_probability": 0.5},
])
def test_degraded_stream_keeps_control_running(faults: dict) -> None:
    emulator, hand = make_pair()
    with hand:
        hand.activate()
        for key, value in faults.items():
            setattr(emulator.faults, key, value)
        start = hand.diagnostics.cycles
        assert wait_until(lambda: hand.diagnostics.cycles > start + 50)
        assert hand.fault is None
        d = hand.diagnostics
        if "duplicate_probability" in faults:
            assert d.duplicate_frames > 0
        if "wrong_dlc_probability" in faults:
            assert d.protocol_errors > 0
        if "unknown_id_probability" in faults:
            assert d.unknown_frames > 0
    emulator.close()


def test_bus_error_is_a_fault_not_a_dead_thread() -> None:
    channel = fresh_channel()
    bus = FlakyBus(channel)
    emulator = AllegroCanEmulator(channel=channel, plant=StaticPlant()).start()
    cfg = AllegroCanConfig(interface="virtual", channel=channel, foreign_listen_s=0.0)
    with AllegroCanHand("hand", cfg, bus=bus) as hand:
        hand.activate()
        bus.failing = True
        assert wait_until(lambda: hand.fault is not None)
        assert "CAN bus error" in hand.fault and hand.diagnostics.bus_errors >= 1
        bus.failing = False
        start = hand.diagnostics.cycles
        assert wait_until(lambda: hand.diagnostics.cycles > start + 5)  # the thread lives on
    bus.shutdown()
    emulator.close()


_EXIT_SCRIPT = """
import atexit, sys, time
from handsdk.drivers.allegro_can import AllegroCanConfig, AllegroCanHand
from handsdk.sim.emulators.allegro_can import AllegroCanEmulator, StaticPlant
emulator = AllegroCanEmulator(channel="exit", plant=StaticPlant()).start()
# Registered first, so it runs last: after the driver's own exit hook.
def report():
    emulator.stop()
    emulator.service(timeout=0.05)  # whatever the driver sent on its way out
    print("servo_on=%s period=%s" % (emulator.is_servo_on, emulator.position_period_ms))
atexit.register(report)
hand = AllegroCanHand("hand", AllegroCanConfig(interface="virtual", channel="exit", foreign_listen_s=0))
hand.connect().activate()
time.sleep(0.05)
assert emulator.is_servo_on
{ending}
"""


@pytest.mark.parametrize("ending", ["sys.exit(0)", "raise KeyboardInterrupt"])
def test_servo_off_at_interpreter_exit_and_ctrl_c(ending: str) -> None:
    script = textwrap.dedent(_EXIT_SCRIPT).format(ending=ending)
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    assert "servo_on=False period=0" in result.stdout, result.stderr


# -- registry ----------------------------------------------------------------------------------------
def test_registered_and_configurable() -> None:
    assert backend_class("hand", "allegro_can") is AllegroCanHand
    cfg = parse_rig_config({"backend": "mujoco", "hand": {"backend": "allegro_can",
                                                         "interface": "virtual", "channel": "x"}})
    assert isinstance(cfg.device_config("hand"), AllegroCanConfig)
    with pytest.raises(ConfigurationError, match="hand_id"):
        parse_rig_config({"hand": {"backend": "allegro_can", "hand_id": 7}})


def test_default_temperature_layout_reads_an_int32_firmware() -> None:
    emulator, hand = make_pair(temperature_period_ms=9, emulator_kwargs={"temperature_layout": "int32"})
    with hand:
        assert wait_until(lambda: len(hand.diagnostics.temperatures_c) == 4)
        assert all(max(v) == 30 for v in hand.diagnostics.temperatures_c.values())
        assert hand.fault is None
    emulator.close()


def test_mismatched_temperature_layout_is_not_a_fire() -> None:
    emulator, hand = make_pair(temperature_period_ms=9, temperature_layout="int32",
                               emulator_kwargs={"temperature_layout": "per_joint"})
    with hand:
        hand.activate()
        assert wait_until(lambda: hand.diagnostics.protocol_errors >= 4)
        assert hand.fault is None and not hand.diagnostics.temperatures_c
    emulator.close()


class _NoSerialEmulator(AllegroCanEmulator):
    def _answer(self, request: p.Request) -> None:
        if request.frame != "SERIAL":
            super()._answer(request)


def test_a_hand_that_does_not_answer_serial_still_connects() -> None:
    channel = fresh_channel()
    emulator = _NoSerialEmulator(channel=channel, plant=StaticPlant()).start()
    cfg = AllegroCanConfig(interface="virtual", channel=channel, foreign_listen_s=0.0, connect_timeout_s=0.1)
    with AllegroCanHand("hand", cfg) as hand:
        assert hand.diagnostics.serial == "" and hand.diagnostics.info is not None
    emulator.close()
