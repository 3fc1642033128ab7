"""The Allegro driver's watchdogs under host stalls and a silent hand (issue 38 items 11 and 12).

The hand runs on a :class:`ManualClock`, so the watchdogs judge time the test sets, not the
machine's load; the emulator is stopped after the handshake and sends only when the test ticks it,
and the driver's reader is stalled on demand (:meth:`FlakyBus.hold`) while frames queue.
"""

from __future__ import annotations

import threading
from collections.abc import Iterator

import can
import numpy as np
import pytest
from allegro_can_helpers import FlakyBus, ManualClock, fresh_channel, wait_until

from handsdk.drivers.allegro_can import AllegroCanConfig, AllegroCanHand
from handsdk.drivers.allegro_can import protocol as p
from handsdk.interfaces import DeviceFaultError, JointTarget
from handsdk.sim.emulators.allegro_can import AllegroCanEmulator, StaticPlant
from handsdk.testing.immutability import sample_mutation

PERIOD = 0.003


class Rig:
    """Emulator, flaky bus, manual clock and an active hand, torques flowing."""

    def __init__(self) -> None:
        channel = fresh_channel()
        self.bus = FlakyBus(channel)
        self.emulator = AllegroCanEmulator(channel=channel, plant=StaticPlant()).start()
        self.clock = ManualClock()
        config = AllegroCanConfig(interface="virtual", channel=channel, foreign_listen_s=0.0)
        self.hand = AllegroCanHand("hand", config, bus=self.bus, clock=self.clock)
        self.hand.connect().activate()
        self.emulator.stop()  # from here on the emulator sends only when ticked
        self.emulator.service()
        assert self.emulator.is_servo_on

    def cycles(self, n: int) -> None:
        """``n`` position periods: the clock moves, the emulator sends, the driver answers."""
        for _ in range(n):
            self.clock.t += PERIOD
            before = self.hand.diagnostics.cycles
            self.emulator.tick()
            assert self.hand.wait_cycle(2.0, after=before)
            self.emulator.service(timeout=0.01)

    def stall(self, seconds: float, queued_cycles: int) -> None:
        """Hold the driver's reader for ``seconds`` of its clock while ``queued_cycles`` cycles queue."""
        self.bus.hold()
        assert wait_until(self.bus.holding.is_set)
        self.clock.t += seconds
        for _ in range(queued_cycles):
            self.emulator.tick()
        self.bus.release()

    def close(self) -> None:
        self.hand.close()
        self.emulator.close()
        self.bus.shutdown()


@pytest.fixture
def rig() -> Iterator[Rig]:
    r = Rig()
    r.cycles(5)
    yield r
    r.close()


def test_an_80_ms_host_stall_with_107_frames_queued_is_not_a_silent_hand(rig: Rig) -> None:
    before, stalls = rig.hand.diagnostics.cycles, rig.hand.diagnostics.host_stalls
    rig.stall(0.080, queued_cycles=27)  # 27 x 4 = 108 frames, as 80 ms at 333 Hz
    assert wait_until(lambda: rig.hand.diagnostics.cycles >= before + 27)
    d = rig.hand.diagnostics
    assert rig.hand.fault is None and d.is_torque_on
    assert d.host_stalls == stalls + 1 and d.longest_stall_s >= 0.080
    rig.emulator.service(timeout=0.01)
    assert rig.emulator.is_servo_on
    torque_frames = rig.emulator.torque_frames
    rig.cycles(3)  # control goes on
    assert rig.emulator.torque_frames >= torque_frames + 12


def test_only_the_newest_queued_cycle_is_controlled(rig: Rig) -> None:
    rig.emulator.service(timeout=0.01)
    torque_frames, stalls = rig.emulator.torque_frames, rig.hand.diagnostics.host_stalls
    rig.stall(0.050, queued_cycles=15)
    assert wait_until(lambda: rig.hand.diagnostics.host_stalls == stalls + 1)
    rig.emulator.service(timeout=0.05)
    assert rig.emulator.torque_frames - torque_frames == 4  # one SET_TORQUE set, not fifteen


def test_a_long_host_stall_faults_as_a_stall_and_switches_the_hand_off(rig: Rig) -> None:
    rig.stall(0.300, queued_cycles=100)
    assert wait_until(lambda: rig.hand.fault is not None)
    assert rig.hand.fault.startswith("host stall") and "300 ms" in rig.hand.fault
    rig.emulator.service(timeout=0.05)
    assert not rig.emulator.is_servo_on and not rig.emulator.pwm.any()


def test_a_silent_hand_faults_as_silent_and_is_switched_off(rig: Rig) -> None:
    stalls = rig.hand.diagnostics.host_stalls

    def listen_a_period() -> bool:  # nothing arrives; the driver listens as the clock moves
        rig.clock.t += PERIOD
        return rig.hand.fault is not None

    assert wait_until(listen_a_period)
    assert rig.hand.fault.startswith("silent hand")
    assert rig.hand.diagnostics.host_stalls == stalls
    rig.emulator.service(timeout=0.05)
    assert not rig.emulator.is_servo_on and not rig.emulator.pwm.any()


def test_a_hand_gone_silent_during_a_stall_is_still_found_silent(rig: Rig) -> None:
    rig.stall(0.150, queued_cycles=0)
    assert wait_until(lambda: rig.hand.fault is not None)
    assert rig.hand.fault.startswith("silent hand")


def test_the_first_fault_cause_is_kept(rig: Rig) -> None:
    rig.stall(0.300, queued_cycles=100)
    assert wait_until(lambda: rig.hand.fault is not None)
    rig.emulator.faults.over_temperature = True
    rig.clock.t += 1.0  # a HAND_INFO poll is due; its reply carries the high-temperature bit
    rig.emulator.service(timeout=0.05)
    rig.cycles(3)
    assert rig.hand.diagnostics.info is not None and rig.hand.diagnostics.info.status.is_over_temperature
    assert rig.hand.fault.startswith("host stall")


def test_back_to_back_commands_move_the_target_at_max_speed(rig: Rig) -> None:
    hand = rig.hand
    start = np.array(hand.command(JointTarget(hand.read().positions)).positions)
    rig.clock.t += 0.68e-3  # twenty commands in 0.68 ms (issue 38 item 12)
    for _ in range(20):
        sent = hand.command(JointTarget(start + 1.0)).positions
    assert np.max(np.abs(sent - start)) == pytest.approx(hand.config.max_speed * 0.68e-3, rel=1e-3)


def test_a_returned_sample_never_changes(rig: Rig) -> None:
    assert sample_mutation(rig.hand.read, lambda: rig.cycles(2)) is None


def test_a_fault_while_activating_still_switches_the_hand_off() -> None:
    channel = fresh_channel()
    bus = FlakyBus(channel)
    emulator = AllegroCanEmulator(channel=channel, plant=StaticPlant()).start()
    config = AllegroCanConfig(interface="virtual", channel=channel, foreign_listen_s=0.0)
    hand = AllegroCanHand("hand", config, bus=bus)
    system_on = p.servo_on(0).arbitration_id

    def fault_in_the_window(message: can.Message) -> None:
        # the control thread faults (the path its watchdogs take) just as SYSTEM_ON goes out
        if message.arbitration_id == system_on:
            bus.on_send = None
            threading.Thread(target=hand._fault_now, args=("injected: a fault while activating",)).start()
            assert wait_until(lambda: hand.fault is not None)

    try:
        hand.connect()
        bus.on_send = fault_in_the_window
        with pytest.raises(DeviceFaultError, match="faulted while activating"):
            hand.activate()
        assert wait_until(lambda: not emulator.is_servo_on)
        assert hand.fault is not None and hand.fault.startswith("injected")
        assert not hand.diagnostics.is_torque_on
    finally:
        hand.close()
        emulator.close()
        bus.shutdown()
