"""``AllegroCanHand``: the Allegro Hand V4 over any python-can bus, with its 333 Hz control thread.

Owns the lifecycle on the wire (reference/allegro.md §1.6), the control thread (§2.1: wait for the
four FINGER_POSE frames of a cycle, taking all frames queued, estimate velocities, PD plus optional gravity feed-forward,
clamp to the per-joint PWM limits of §1.5, send the four SET_TORQUE frames) and the safety below
the API (watchdogs, fault bits, bus errors, servo off on every exit path). Frame layouts come from
:mod:`.protocol` only; the bus from :mod:`handsdk.drivers._can`.

Threading: the public methods run on the caller's thread; the control thread owns the bus reads.
``_lock`` guards the target, the newest state and the torque switch; sends are serialised by
``_send_lock`` (python-can buses are not guaranteed thread-safe for concurrent sends).

Why this module is past 400 lines: the lifecycle, the loop and its safety share one piece of state
(the torque switch) whose every transition must send frames; splitting them scatters that.
"""

from __future__ import annotations

import atexit
import logging
import threading
import time
import weakref
from dataclasses import dataclass, field
from typing import Any, ClassVar, TypeVar

import can
import numpy as np

from handsdk.control.pd import PDLaw, VelocityEstimator
from handsdk.drivers import _can
from handsdk.drivers.allegro_can import protocol
from handsdk.drivers.allegro_can.config import AllegroCanConfig
from handsdk.hands import allegro
from handsdk.interfaces import (
    Clock,
    ConfigurationError,
    DeviceFaultError,
    DeviceNotFoundError,
    DeviceTimeoutError,
    Hand,
    HandState,
    JointTarget,
    ProtocolError,
)
from handsdk.interfaces.samples import FloatArray
from handsdk.interfaces.specs import HandSpec

logger = logging.getLogger(__name__)

_OPEN_HANDS: weakref.WeakSet[AllegroCanHand] = weakref.WeakSet()
_Reply = TypeVar("_Reply", protocol.HandInfo, protocol.SerialNumber)


def _close_open_hands() -> None:
    """Interpreter exit (also after an unhandled Ctrl-C): servo off on every hand still open."""
    for hand in list(_OPEN_HANDS):
        try:
            hand.close()
        except Exception:
            logger.exception("closing %s at interpreter exit failed", hand.label)


class HandInUseError(DeviceFaultError):
    """Another host is already sending torques to this hand id; we refuse to fight it."""


@dataclass
class Diagnostics:
    """What the control thread has seen since connect (read with :meth:`AllegroCanHand.diagnostics`).

    Attributes:
        cycles: complete position cycles received.
        protocol_errors: frames with a known id but a wrong DLC.
        unknown_frames: frames with an id the protocol does not define.
        duplicate_frames: a finger's position frame twice within one cycle.
        host_stalls: steps in which the control thread found two or more cycles queued (it had
            been held up; only the newest was controlled).
        longest_stall_s: the longest such hold-up, s on the hand's clock.
        bus_errors: python-can errors on send or receive.
        info: the newest HAND_INFO reply.
        serial: the serial number read at connect.
        temperatures_c: newest TEMPERATURE values by sensor index.
        is_holding: no new command for ``command_timeout_s``; the loop holds the last target.
        is_torque_on: the loop is sending torques.
        cpu_seconds: control-thread CPU time since the thread started.
        wall_seconds: wall time since the thread started.
    """

    cycles: int = 0
    protocol_errors: int = 0
    unknown_frames: int = 0
    duplicate_frames: int = 0
    host_stalls: int = 0
    longest_stall_s: float = 0.0
    bus_errors: int = 0
    info: protocol.HandInfo | None = None
    serial: str = ""
    temperatures_c: dict[int, tuple[int, ...]] = field(default_factory=dict)
    is_holding: bool = False
    is_torque_on: bool = False
    cpu_seconds: float = 0.0
    wall_seconds: float = 0.0


class AllegroCanHand(Hand):
    """An Allegro V4 hand on a CAN bus.

    Args:
        name: the device's name in its rig.
        config: bus, side, hand id, gains, limits, watchdogs.
        bus: an already-open python-can bus to use instead of opening one from ``config`` (tests
            wrap the virtual bus to inject errors); the caller keeps ownership.
        clock: stamps the samples (default: monotonic).

    Example (``handsdk emulate allegro --channel demo`` or the emulator on the same virtual bus)::

        cfg = AllegroCanConfig(interface="virtual", channel="demo")
        with AllegroCanHand("hand", cfg) as hand:
            hand.activate()
            hand.command(JointTarget(allegro.HOME))
    """

    backend: ClassVar[str] = "allegro_can"
    Config: ClassVar[type[AllegroCanConfig]] = AllegroCanConfig

    def __init__(self, name: str = "hand", config: AllegroCanConfig | None = None, *,
                 bus: can.BusABC | None = None, clock: Clock | None = None) -> None:
        cfg = config if config is not None else AllegroCanConfig()
        base = allegro.allegro_spec(max_step=cfg.max_step)
        spec = HandSpec(name=f"allegro_v4_{cfg.side}", joint_names=base.joint_names,
                        lower=base.lower, upper=base.upper,
                        torque_limits=base.torque_limits * cfg.torque_scale,
                        max_step=base.max_step, active_joints=base.active_joints,
                        max_speed=cfg.max_speed)
        super().__init__(name, spec, clock)
        self.config = cfg
        self._external_bus = bus
        self._bus: can.BusABC | None = None
        self._where = f"{cfg.interface}:{cfg.channel} hand id {cfg.hand_id}"
        self._pwm_limit = np.floor(allegro.PWM_LIMIT * cfg.torque_scale)
        self._law = PDLaw(np.array(cfg.kp_pwm) / protocol.PWM_PER_DUTY,
                          np.array(cfg.kd_pwm) / protocol.PWM_PER_DUTY,
                          self._pwm_limit / protocol.PWM_PER_DUTY)
        self._gravity: Any = None
        self._lock = threading.Lock()
        self._send_lock = threading.Lock()
        self._command_lock = threading.Lock()
        self._cycle = threading.Condition(self._lock)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._latest: HandState | None = None
        self._target = np.array(allegro.HOME)
        self._last_command = 0.0
        self._restart_estimator = False
        self._torque_on = False
        self.diagnostics = Diagnostics()
        self._warned: dict[str, float] = {}
        # Cycle completion times (perf_counter s), a ring the benchmark reads.
        self._cycle_times = np.zeros(1 << 16)

    @property
    def label(self) -> str:
        return f"hand {self.name!r} (allegro_can, {self._where})"

    @classmethod
    def from_config(cls, name: str, config: AllegroCanConfig, resources: Any) -> AllegroCanHand:
        return cls(name, config, clock=resources.clock)

    # -- lifecycle hooks ----------------------------------------------------------------------
    def _connect(self) -> None:
        cfg = self.config
        if cfg.gravity_compensation:
            if cfg.side == "left":
                raise ConfigurationError(f"{self.label}: gravity_compensation has a right-hand "
                                         f"model only; set it false for a left hand")
            from handsdk.drivers.allegro_can.gravity import GravityModel
            self._gravity = GravityModel(cfg.palm_quat)
        self._bus = self._external_bus or _can.open_bus(cfg.interface, cfg.channel, cfg.bitrate,
                                                        self.label)
        try:
            self._handshake()
            self._start_thread()
            self._wait_first_cycle()
        except BaseException:
            self._stop_thread()
            self._release_bus()
            raise
        _OPEN_HANDS.add(self)
        # Re-registered at every connect so it runs before exit hooks registered earlier (atexit
        # is last-in, first-out): the hand goes quiet before its bus owners clean up.
        atexit.unregister(_close_open_hands)
        atexit.register(_close_open_hands)

    def _handshake(self) -> None:
        """Drain, refuse a hand in use, servo off, read identity, configure the streams (§1.6)."""
        cfg, bus = self.config, self._require_bus()
        _can.drain(bus)
        self._refuse_foreign_torques(time.monotonic() + cfg.foreign_listen_s)
        self._transmit(protocol.servo_off(cfg.hand_id))
        info = self._ask("HAND_INFO", protocol.HandInfo)
        if info.is_left != (cfg.side == "left"):
            raise ConfigurationError(
                f"{self.label}: config says side={cfg.side!r} but the hand reports a "
                f"{'left' if info.is_left else 'right'} hand (HAND_INFO byte 4); fix `side`")
        if info.hardware_version >> 8 != 4:
            logger.warning("%s reports hardware version %#06x, not a V4 (§1.4); continuing",
                           self.label, info.hardware_version)
        try:
            serial = self._ask("SERIAL", protocol.SerialNumber)
            self.diagnostics.serial = serial.full
        except DeviceNotFoundError:  # identity is nice to have; HAND_INFO already proved the hand
            logger.warning("%s answers HAND_INFO but not SERIAL; continuing", self.label)
        self.diagnostics.info = info
        logger.info("%s: serial %s, firmware %#06x, board %d C", self.label, self.diagnostics.serial
                    or "unknown", info.firmware_version, info.temperature_c)
        self._transmit(protocol.set_period(cfg.position_period_ms, 0, cfg.temperature_period_ms,
                                           cfg.hand_id))

    def _refuse_foreign_torques(self, deadline: float) -> None:
        bus = self._require_bus()
        while True:
            rx = _can.receive_until(bus, deadline)
            if rx is None:
                return
            if self._is_foreign_torque(rx):
                raise HandInUseError(
                    f"{self.label}: another host is sending SET_TORQUE frames to this hand "
                    f"(id {rx.arbitration_id:#x}); stop it before connecting")

    def _is_foreign_torque(self, rx: _can.Received) -> bool:
        command_id, hand_id = protocol.split_id(rx.arbitration_id)
        kind = protocol.BY_COMMAND.get(command_id)
        return (kind is not None and kind.name == "SET_TORQUE" and hand_id == self.config.hand_id
                and not rx.is_remote)

    def _ask(self, name: str, kind: type[_Reply]) -> _Reply:
        """RTR ``name`` and wait for its reply, a ``kind`` (other frames are ignored here)."""
        cfg, bus = self.config, self._require_bus()
        self._transmit(protocol.request(name, 0, cfg.hand_id))
        wanted = protocol.can_id(protocol.BY_NAME[name].command_id, cfg.hand_id)
        deadline = time.monotonic() + cfg.connect_timeout_s
        while (rx := _can.receive_until(bus, deadline)) is not None:
            if rx.arbitration_id == wanted and not rx.is_remote:
                try:
                    reply = protocol.decode(rx, cfg.temperature_layout)
                except ProtocolError as err:
                    raise ProtocolError(f"{self.label}: bad {name} reply: {err}") from err
                if not isinstance(reply, kind):
                    raise ProtocolError(f"{self.label}: the {name} reply decodes as {type(reply).__name__}")
                return reply
        raise DeviceNotFoundError(
            f"{self.label}: no reply to {name} within {cfg.connect_timeout_s} s. Is the hand "
            f"powered, the bus at 1 Mbit/s, and the hand id {cfg.hand_id} right?")

    def _wait_first_cycle(self) -> None:
        with self._cycle:
            if not self._cycle.wait_for(lambda: self._latest is not None or self._fault is not None,
                                        timeout=max(self.config.connect_timeout_s, 20 * self.config.period)):
                raise DeviceTimeoutError(
                    f"{self.label}: the hand answers but streams no positions after SET_PERIOD "
                    f"{self.config.position_period_ms} ms; power-cycle it and retry")

    def _activate(self) -> None:
        with self._lock:
            if self._latest is None:
                raise DeviceTimeoutError(f"{self.label}: no joint state yet; cannot activate")
            self._target = np.array(self._latest.positions)
            self._last_command = self.clock.now()
            self._restart_estimator = True  # a reset posture must not read as a velocity
            self.diagnostics.is_holding = False
            # On before SYSTEM_ON goes out: a fault from here on sends SYSTEM_OFF.
            self._torque_on = True
            self.diagnostics.is_torque_on = True
        try:
            self._transmit(protocol.servo_on(self.config.hand_id))
        except BaseException:
            self._torque_off()
            raise
        if self._fault is not None:  # faulted meanwhile: its SYSTEM_OFF may have gone out first
            self._torque_off()
            raise DeviceFaultError(f"{self.label} faulted while activating ({self._fault}); "
                                   f"clear_fault() first")

    def _deactivate(self) -> None:
        self._torque_off()

    def _close(self) -> None:
        _OPEN_HANDS.discard(self)
        try:
            self._torque_off()
            self._stop_thread()
            self._transmit(protocol.set_period(0, 0, 0, self.config.hand_id))  # §1.6 shutdown
            self._transmit(protocol.servo_off(self.config.hand_id))
        finally:
            self._release_bus()

    def _torque_off(self) -> None:
        """Torques to zero, then servo off; best effort on a broken bus (errors are logged)."""
        with self._lock:
            self._torque_on = False
            self.diagnostics.is_torque_on = False
        zero = np.zeros(4, dtype=np.int16)
        for finger in range(protocol.N_FINGERS):
            self._transmit(protocol.set_torque(finger, zero, self.config.hand_id), quiet=True)
        self._transmit(protocol.servo_off(self.config.hand_id), quiet=True)

    def _release_bus(self) -> None:
        bus, self._bus = self._bus, None
        if bus is not None and bus is not self._external_bus:
            bus.shutdown()

    # -- Hand hooks ---------------------------------------------------------------------------
    def command(self, target: JointTarget) -> JointTarget:
        """Thread-safe :meth:`Hand.command`; returns the target the loop will servo to."""
        with self._command_lock:
            return super().command(target)

    def _read(self) -> HandState:
        with self._lock:
            if self._latest is None:
                raise DeviceTimeoutError(f"{self.label}: no joint state received yet")
            return self._latest

    def _send(self, target: JointTarget) -> JointTarget:
        with self._lock:
            self._target = np.array(target.positions)
            self._last_command = self.clock.now()
            self.diagnostics.is_holding = False
        return target

    def wait_cycle(self, timeout: float = 1.0, after: int | None = None) -> bool:
        """Block until the control thread completes a cycle (the next one, or any after cycle
        number ``after``) or faults; False on timeout."""
        with self._cycle:
            start = self.diagnostics.cycles if after is None else after
            return self._cycle.wait_for(lambda: self.diagnostics.cycles > start or self._fault is not None,
                                        timeout=timeout)

    def cycle_times(self) -> FloatArray:
        """perf_counter s of the most recent completed cycles (at most 65536), oldest first."""
        with self._lock:
            n = self.diagnostics.cycles
            ring = self._cycle_times
            if n <= ring.size:
                return ring[:n].copy()
            k = n % ring.size
            return np.concatenate([ring[k:], ring[:k]])

    # -- the control thread -------------------------------------------------------------------
    def _start_thread(self) -> None:
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name=f"allegro-can-{self.name}", daemon=True)
        self._thread.start()

    def _stop_thread(self) -> None:
        self._stop.set()
        thread, self._thread = self._thread, None
        if thread is not None and thread is not threading.current_thread():
            thread.join(timeout=2.0)

    def _run(self) -> None:
        loop = _Loop(self)
        while not self._stop.is_set():
            try:
                loop.step()
            except (can.CanError, OSError) as err:
                with self._lock:
                    self.diagnostics.bus_errors += 1
                self._fault_now(f"CAN bus error: {err}")
                self._stop.wait(self.config.period)
            except Exception as err:
                logger.exception("%s control thread error", self.label)
                self._fault_now(f"control thread error: {err!r}")
                self._stop.wait(self.config.period)

    def _fault_now(self, reason: str) -> None:
        """Torques to zero and servo off, then a readable fault state."""
        was_on = self._torque_on
        self._set_fault(reason)
        if was_on:
            self._torque_off()
        with self._cycle:
            self._cycle.notify_all()

    def _transmit(self, frame: protocol.RawFrame, quiet: bool = False) -> None:
        bus = self._bus
        if bus is None:
            return
        try:
            with self._send_lock:
                _can.send(bus, frame)
        except (can.CanError, OSError) as err:
            if not quiet:
                raise
            logger.warning("%s: could not send %#x: %s", self.label, frame.arbitration_id, err)

    def _transmit_torques(self, ids: list[int], payloads: tuple[bytes, ...]) -> None:
        """The loop's four SET_TORQUE frames, back to back (raises ``can.CanError``)."""
        bus = self._bus
        if bus is None:
            return
        with self._send_lock:
            for arbitration_id, data in zip(ids, payloads):
                bus.send(can.Message(arbitration_id=arbitration_id, is_extended_id=False, data=data))

    def _require_bus(self) -> can.BusABC:
        if self._bus is None:
            raise DeviceNotFoundError(f"{self.label}: the bus is closed")
        return self._bus

    def _warn_limited(self, key: str, message: str, *args: object) -> None:
        """A warning at most once a second per kind (unknown ids can flood, §4 item 7)."""
        now = time.monotonic()
        if now - self._warned.get(key, -10.0) >= 1.0:
            self._warned[key] = now
            logger.warning(message, *args)


class _Loop:
    """One receive-decode-control step of the thread; state that only the thread touches.

    Each step waits up to one period for a frame, then takes every frame already queued, so a
    thread that was held up (a host stall: the frames queue in the bus) catches up in one step.
    Of the cycles completed in a step all update the velocity estimate, stamped by their receive
    times, but only the newest is controlled: torques from stale positions are never sent.

    Two watchdogs tell the two ways torques stop being updated apart:

    * a silent hand: ``missed_cycles_fault`` periods of *listening* with no complete cycle (time
      spent waiting on the bus with nothing complete arriving; a stalled thread is not listening,
      so a stall is never taken for silence);
    * a host stall: the thread fell behind the stream (two or more cycles queued) for longer than
      ``stall_fault_s`` while torques were on: the hand ran that long on old torques.

    Both zero the torques, send SYSTEM_OFF and say which it was.
    """

    def __init__(self, hand: AllegroCanHand) -> None:
        cfg = hand.config
        self.hand = hand
        self.period = cfg.period
        self.counts = np.zeros(16, dtype=np.float64)
        self.mask = 0
        self.velocity = VelocityEstimator(16, cfg.velocity_cutoff_hz, cfg.period)
        # Watchdogs run on the hand's clock (monotonic on hardware, simulated time in the loop),
        # so a paused simulation is not mistaken for a silent hand.
        now = hand.clock.now()
        self.silence = 0.0  # s of listening since the last complete cycle
        self.last_control = now
        self.next_poll = now + cfg.info_poll_s
        self.silent_fault = False
        self.cpu0 = time.thread_time()
        self.wall0 = time.perf_counter()
        self.frame_type = protocol.BY_COMMAND
        first_pose = protocol.BY_NAME["FINGER_POSE"].command_id
        first_torque = protocol.BY_NAME["SET_TORQUE"].command_id
        self.pose_ids = {protocol.can_id(first_pose + f, cfg.hand_id): f for f in range(4)}
        self.torque_ids = [protocol.can_id(first_torque + f, cfg.hand_id) for f in range(4)]

    def step(self) -> None:
        hand, cfg = self.hand, self.hand.config
        bus = hand._require_bus()
        listening_since = hand.clock.now()
        first = _can.receive_until(bus, time.monotonic() + self.period)
        batch = [first, *_can.receive_queued(bus)] if first is not None else []
        now = hand.clock.now()
        cycles: list[tuple[FloatArray, float]] = []  # (counts, receive timestamp) per completed cycle
        for rx in batch:
            finger = self.pose_ids.get(rx.arbitration_id)
            if finger is not None and not rx.is_remote:
                counts = self.on_positions(finger, rx.data)
                if counts is not None:
                    cycles.append((counts, rx.timestamp))
            else:
                self.on_other(rx)
        if cycles:
            self.on_cycles(cycles, len(batch), now)
        else:
            self.silence += max(0.0, now - listening_since)
            limit = cfg.missed_cycles_fault * self.period
            if self.silence > limit and not self.silent_fault:
                self.silent_fault = True
                hand._fault_now(f"silent hand: no complete position cycle for {1000 * self.silence:.0f} ms "
                                f"of listening (limit {cfg.missed_cycles_fault} cycles, {1000 * limit:.0f} ms); "
                                f"is the hand powered and its cable in?")
        if now >= self.next_poll:
            self.next_poll = now + cfg.info_poll_s
            hand._transmit(protocol.request("HAND_INFO", 0, cfg.hand_id))

    def on_positions(self, finger: int, data: bytes) -> FloatArray | None:
        """Take one finger's frame; the cycle's 16 counts when it completes one, else None."""
        hand = self.hand
        try:
            counts = protocol.decode_positions(data)
        except ProtocolError as err:
            hand.diagnostics.protocol_errors += 1
            hand._warn_limited("dlc", "%s: dropped a frame: %s", hand.label, err)
            return None
        bit = 1 << finger
        if self.mask & bit:
            hand.diagnostics.duplicate_frames += 1
        self.counts[4 * finger:4 * finger + 4] = counts
        self.mask |= bit
        if self.mask != 0xF:
            return None
        self.mask = 0
        return self.counts.copy()

    def on_cycles(self, cycles: list[tuple[FloatArray, float]], n_frames: int, now: float) -> None:
        """The cycles completed in one step, oldest first: estimate, judge a stall, control."""
        hand = self.hand
        self.silence = 0.0
        self.silent_fault = False
        with hand._lock:
            if hand._restart_estimator:
                hand._restart_estimator = False
                self.velocity.reset()
        newest = cycles[-1][1]
        q = qdot = self.counts
        for counts, received in cycles:  # older cycles back-dated by their receive times
            q = counts * protocol.RAD_PER_COUNT
            qdot = self.velocity.update(q, now - (newest - received))
        behind, self.last_control = now - self.last_control, now
        if len(cycles) > 1:
            self.on_stall(behind, n_frames)
        self.control(q, qdot, now, len(cycles))

    def on_stall(self, behind: float, n_frames: int) -> None:
        """The thread fell behind the stream by ``behind`` s (``n_frames`` frames were queued)."""
        hand, cfg = self.hand, self.hand.config
        d = hand.diagnostics
        d.host_stalls += 1
        d.longest_stall_s = max(d.longest_stall_s, behind)
        if behind > cfg.stall_fault_s and hand._torque_on and hand._fault is None:
            hand._fault_now(f"host stall: the control thread did not run for {1000 * behind:.0f} ms "
                            f"(limit stall_fault_s={cfg.stall_fault_s} s) while the hand kept streaming "
                            f"({n_frames} frames were queued), so it ran on old torques; is the host "
                            f"overloaded?")
        elif behind > cfg.stall_fault_s / 4:  # shorter hold-ups are a loaded host's normal jitter
            hand._warn_limited("stall", "%s: the control thread fell %.0f ms behind (%d frames queued); "
                               "caught up", hand.label, 1000 * behind, n_frames)

    def control(self, q: FloatArray, qdot: FloatArray, now: float, n_cycles: int) -> None:
        """PD (plus gravity) on the newest state, the four SET_TORQUE frames, the new state."""
        hand, cfg = self.hand, self.hand.config
        with hand._lock:
            torque_on = hand._torque_on and hand._fault is None
            target = hand._target
            stale = now - hand._last_command > cfg.command_timeout_s
        pwm = np.zeros(16, dtype=np.int16)
        if torque_on:
            if stale and not hand.diagnostics.is_holding:
                hand._warn_limited("hold", "%s: no command for %.2f s; holding the last target",
                                   hand.label, cfg.command_timeout_s)
            feedforward = hand._gravity.duty(q) if hand._gravity is not None else None
            duty = hand._law.torque(target, q, qdot, feedforward)
            # §1.5: clamp per joint, in PWM counts, after scaling by 1200.
            pwm = np.clip(np.rint(duty * protocol.PWM_PER_DUTY), -hand._pwm_limit, hand._pwm_limit).astype(np.int16)
            hand._transmit_torques(self.torque_ids, protocol.hand_torque_payloads(pwm.tolist()))
        torques = protocol.pwm_to_duty(pwm) * allegro.DUTY_TO_NEWTON_METRE
        state = HandState(now, hand.name, q, qdot, torques)
        with hand._cycle:
            hand._latest = state
            d = hand.diagnostics
            d.is_holding = torque_on and stale
            stamp = time.perf_counter()
            for _ in range(n_cycles):
                hand._cycle_times[d.cycles % hand._cycle_times.size] = stamp
                d.cycles += 1
            d.cpu_seconds = time.thread_time() - self.cpu0
            d.wall_seconds = time.perf_counter() - self.wall0
            hand._cycle.notify_all()

    def on_other(self, rx: _can.Received) -> None:
        hand, cfg = self.hand, self.hand.config
        command_id, hand_id = protocol.split_id(rx.arbitration_id)
        if self.frame_type.get(command_id) is None:
            hand.diagnostics.unknown_frames += 1
            logger.debug("%s: unknown CAN id %#x", hand.label, rx.arbitration_id)
            return
        if hand_id != cfg.hand_id or rx.is_remote:
            return
        try:
            message = protocol.decode(rx, cfg.temperature_layout)
        except ProtocolError as err:
            hand.diagnostics.protocol_errors += 1
            hand._warn_limited("dlc", "%s: dropped a frame: %s", hand.label, err)
            return
        if isinstance(message, protocol.HandInfo):
            hand.diagnostics.info = message
            if message.status.is_over_temperature:
                hand._fault_now("the hand reports its high-temperature fault bit (HAND_INFO, §1.4)")
            elif message.status.has_internal_fault:
                hand._fault_now("the hand reports an internal-communication fault (HAND_INFO, §1.4)")
        elif isinstance(message, protocol.Temperature):
            if not all(-40 <= c <= 250 for c in message.celsius):  # a layout mismatch, not a fire
                hand.diagnostics.protocol_errors += 1
                hand._warn_limited("temp", "%s: implausible TEMPERATURE %s; is temperature_layout "
                                   "(%s) right for this firmware?", hand.label, message.celsius,
                                   cfg.temperature_layout)
                return
            hand.diagnostics.temperatures_c[message.index] = message.celsius
            if max(message.celsius) > cfg.max_temperature_c:
                hand._fault_now(f"temperature {max(message.celsius)} C at sensor {message.index} "
                                f"is above max_temperature_c={cfg.max_temperature_c}")
        elif isinstance(message, protocol.TorqueCommand) and hand._torque_on:
            hand._fault_now("another host is sending SET_TORQUE frames to this hand")
