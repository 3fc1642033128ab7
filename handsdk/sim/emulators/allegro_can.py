"""A firmware emulator of the Allegro Hand V4: the real CAN protocol on any python-can bus.

Owns the hand's side of reference/allegro.md §1: it answers HAND_INFO, SERIAL, TEMPERATURE, IMU and
FINGER_POSE requests, obeys SYSTEM_ON/OFF and SET_PERIOD, takes SET_TORQUE duty, drives a physics
plant with it (by default the MuJoCo world, ``SimConfig(hand_drive="torque")``), and streams
quantised encoder counts at the configured period. A thermal model heats the joints under sustained
torque and raises the high-temperature status bit (§1.4). Faults are injected on demand
(:class:`EmulatorFaults`): dropped, late, duplicated frames, wrong DLC, unknown ids, the
over-temperature and internal-fault bits, silence.

Uses only the frame table and codec of :mod:`handsdk.drivers.allegro_can.protocol` and the bus
helper :mod:`handsdk.drivers._can`; never the driver's logic.

>>> import can
>>> bus = can.Bus(interface="virtual", channel="emu-doctest")
>>> with AllegroCanEmulator(channel="emu-doctest", plant=StaticPlant()) as emulator:
...     _ = bus.send(_can.to_message(protocol.request("SERIAL")))
...     _ = emulator.service()
...     protocol.decode(_can.from_message(bus.recv(1.0)))
SerialNumber(text='EMU00001')
>>> bus.shutdown()
"""

from __future__ import annotations

import collections
import logging
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Protocol

import can
import numpy as np

from handsdk.drivers import _can
from handsdk.drivers.allegro_can import protocol
from handsdk.hands import allegro
from handsdk.interfaces.errors import DeviceTimeoutError, ProtocolError
from handsdk.interfaces.samples import FloatArray

logger = logging.getLogger(__name__)

UNKNOWN_COMMAND_ID = 0xF2  # "unknown command 242" from allegro_hand_ros2_v5#4 (§4 item 7)


class HandPlant(Protocol):
    """What the emulator drives: :class:`handsdk.sim.world.World` in torque mode satisfies it."""

    @property
    def timestep(self) -> float: ...

    def hand_positions(self) -> FloatArray: ...

    def set_hand_torques(self, torques: FloatArray) -> None: ...

    def step(self, n_physics_steps: int = 1) -> None: ...


class StaticPlant:
    """A plant that stays at one posture (rad): for protocol tests and the rate benchmark."""

    timestep = 0.001

    def __init__(self, positions: FloatArray | None = None) -> None:
        self.positions = np.array(allegro.HOME if positions is None else positions, dtype=float)
        self.torques = np.zeros(16)

    def hand_positions(self) -> FloatArray:
        return np.array(self.positions)

    def set_hand_torques(self, torques: FloatArray) -> None:
        self.torques = np.array(torques)

    def step(self, n_physics_steps: int = 1) -> None:
        pass


def world_plant(seed: int = 0) -> HandPlant:
    """The seeds' MuJoCo scene with its hand taking torques (the software-in-the-loop plant)."""
    from handsdk.sim.config import SimConfig
    from handsdk.sim.world import World

    return World(SimConfig(hand_drive="torque", seed=seed))


@dataclass
class EmulatorFaults:
    """Faults to inject; change the fields at any time (each applies from the next frame).

    Attributes:
        drop_probability: chance each position frame is not sent.
        duplicate_probability: chance each position frame is sent twice.
        late_probability: chance each position frame is held back by ``late_s``.
        late_s: s a late frame is held back.
        wrong_dlc_probability: chance each position frame is sent with 6 data bytes.
        unknown_id_probability: chance each cycle also sends a frame with an undefined id.
        over_temperature: force the HAND_INFO high-temperature bit (§1.4 bit 1).
        internal_fault: force the internal-communication fault bit (§1.4 bit 2).
        silent: send nothing at all, answer nothing (a hand whose transmitter died); what
            arrives is still obeyed.
    """

    drop_probability: float = 0.0
    duplicate_probability: float = 0.0
    late_probability: float = 0.0
    late_s: float = 0.002
    wrong_dlc_probability: float = 0.0
    unknown_id_probability: float = 0.0
    over_temperature: bool = False
    internal_fault: bool = False
    silent: bool = False


@dataclass
class ThermalModel:
    """Joint temperatures: heating with duty squared, first-order cooling to ambient.

    Not published (the firmware's thermal behaviour is undocumented); chosen so that full duty
    held for minutes trips the bit, as a stalled geared motor would.
    """

    ambient_c: float = 30.0
    heating_c_per_s: float = 2.0  # at full duty on a joint
    cooling_time_constant_s: float = 120.0
    over_temperature_c: float = 75.0
    joints_c: FloatArray = field(default_factory=lambda: np.full(16, 30.0))

    def update(self, duty: FloatArray, dt: float) -> None:
        rise = self.heating_c_per_s * np.square(duty)
        cool = (self.joints_c - self.ambient_c) / self.cooling_time_constant_s
        self.joints_c += dt * (rise - cool)

    @property
    def is_over(self) -> bool:
        return bool(np.max(self.joints_c) >= self.over_temperature_c)


class AllegroCanEmulator:
    """The hand's firmware on a CAN bus.

    Args:
        channel, interface: the bus to open (default: python-can ``virtual``).
        bus: an open bus to use instead (kept open on close).
        plant: the physics behind it (default :func:`world_plant`).
        side: what HAND_INFO byte 4 reports.
        hand_id: the 2-bit id it answers to (§1.2).
        serial: 8 ASCII characters for SERIAL.
        temperature_layout: how TEMPERATURE frames are packed (§1.3; both layouts exist).
        seed: seeds the fault injection.

    ``start()`` runs it in real time on a thread; ``tick()`` / ``service()`` step it by hand.
    """

    def __init__(self, channel: str = "allegro", interface: str = "virtual", *,
                 bus: can.BusABC | None = None, plant: HandPlant | None = None,
                 side: str = "right", hand_id: int = 0, serial: str = "EMU00001",
                 temperature_layout: protocol.TemperatureLayout = "int32", seed: int = 0,
                 hardware_version: int = 0x0400, firmware_version: int = 0x0102) -> None:
        self._owns_bus = bus is None
        self.bus = bus if bus is not None else _can.open_bus(interface, channel, protocol.BITRATE,
                                                             f"Allegro emulator on {channel}")
        self.plant: HandPlant = plant if plant is not None else world_plant(seed)
        self.side, self.hand_id, self.serial = side, hand_id, serial
        self.temperature_layout: protocol.TemperatureLayout = temperature_layout
        self.hardware_version, self.firmware_version = hardware_version, firmware_version
        self.faults = EmulatorFaults()
        self.thermal = ThermalModel()
        self.rng = np.random.default_rng(seed)
        self.is_servo_on = False
        self.position_period_ms = 0
        self.imu_period_ms = 0
        self.temperature_period_ms = 0
        self.pwm = np.zeros(16, dtype=np.int16)
        self.torque_frames = 0  # SET_TORQUE frames received, for tests and the benchmark
        self.cycles = 0
        self.tick_times: collections.deque[float] = collections.deque(maxlen=1 << 16)  # perf_counter s
        self._elapsed_ms = 0
        self._late: list[tuple[float, protocol.RawFrame]] = []
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._lock = threading.Lock()

    # -- lifecycle ----------------------------------------------------------------------------
    def start(self) -> AllegroCanEmulator:
        """Run in real time on a daemon thread until :meth:`stop`."""
        if self._thread is None:
            self._stop.clear()
            self._thread = threading.Thread(target=self._run, name="allegro-emulator", daemon=True)
            self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None

    def close(self) -> None:
        self.stop()
        if self._owns_bus:
            self.bus.shutdown()

    def __enter__(self) -> AllegroCanEmulator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- the hand's behaviour -----------------------------------------------------------------
    def service(self, timeout: float = 0.0) -> int:
        """Handle every frame that arrives within ``timeout`` s (the first wait only); send due
        late frames. Returns how many frames were handled."""
        handled = 0
        self._send_due_late()
        message = self.bus.recv(timeout=timeout)
        while message is not None:
            self._handle(_can.from_message(message))
            handled += 1
            message = self.bus.recv(timeout=0.0)
        return handled

    def tick(self) -> None:
        """One position period: torques into the plant, physics, temperatures, then the streams."""
        with self._lock:
            period_ms = self.position_period_ms or 3
            duty = protocol.pwm_to_duty(self.pwm) if self.is_servo_on else np.zeros(16)
            self.plant.set_hand_torques(duty * allegro.DUTY_TO_NEWTON_METRE)
            n = max(1, round(period_ms / 1000.0 / self.plant.timestep))
            self.plant.step(n)
            self.thermal.update(duty, period_ms / 1000.0)
            self._elapsed_ms += period_ms
            self.cycles += 1
        if self.position_period_ms:
            self._send_positions()
        if self.temperature_period_ms and self._elapsed_ms % self.temperature_period_ms < period_ms:
            for index in range(protocol.N_FINGERS):
                self._emit(self._temperature_frame(index))

    def status(self) -> protocol.HandStatus:
        return protocol.HandStatus(self.is_servo_on, self.faults.over_temperature or self.thermal.is_over,
                                   self.faults.internal_fault)

    def _handle(self, rx: _can.Received) -> None:
        _command_id, hand_id = protocol.split_id(rx.arbitration_id)
        if hand_id != self.hand_id:
            return
        try:
            message = protocol.decode(rx, self.temperature_layout)
        except ProtocolError:
            logger.debug("emulator ignores frame %#x %s", rx.arbitration_id, rx.data.hex())
            return
        with self._lock:
            if isinstance(message, protocol.TorqueCommand):
                self.pwm[4 * message.finger:4 * message.finger + 4] = message.pwm
                self.torque_frames += 1
            elif isinstance(message, protocol.ServoCommand):
                self.is_servo_on = message.is_on
                if not message.is_on:
                    self.pwm[:] = 0
            elif isinstance(message, protocol.PeriodCommand):
                self.position_period_ms = message.position_ms
                self.imu_period_ms = message.imu_ms
                self.temperature_period_ms = message.temperature_ms
        if isinstance(message, protocol.Request):
            self._answer(message)

    def _answer(self, request: protocol.Request) -> None:
        if request.frame == "HAND_INFO":
            info = protocol.HandInfo(self.hardware_version, self.firmware_version, self.side == "left",
                                     round(float(np.max(self.thermal.joints_c))), self.status())
            self._emit(protocol.hand_info(info, self.hand_id))
        elif request.frame == "SERIAL":
            self._emit(protocol.serial_number(self.serial, self.hand_id))
        elif request.frame == "FINGER_POSE":
            self._emit(self._position_frame(request.index))
        elif request.frame == "TEMPERATURE":
            self._emit(self._temperature_frame(request.index))
        elif request.frame == "IMU":
            self._emit(protocol.imu(0, 0, 0, self.hand_id))

    def _position_frame(self, finger: int) -> protocol.RawFrame:
        counts = protocol.radians_to_counts(self.plant.hand_positions()[4 * finger:4 * finger + 4])
        return protocol.finger_positions(finger, counts, self.hand_id)

    def _temperature_frame(self, index: int) -> protocol.RawFrame:
        joints = np.rint(self.thermal.joints_c[4 * index:4 * index + 4]).astype(int)
        values = [int(joints.max())] if self.temperature_layout == "int32" else [int(v) for v in joints]
        return protocol.temperature(index, values, self.temperature_layout, self.hand_id)

    def _send_positions(self) -> None:
        f, rng = self.faults, self.rng
        for finger in range(protocol.N_FINGERS):
            frame = self._position_frame(finger)
            if f.drop_probability and rng.random() < f.drop_probability:
                continue
            if f.wrong_dlc_probability and rng.random() < f.wrong_dlc_probability:
                frame = frame._replace(data=frame.data[:6])
            if f.late_probability and rng.random() < f.late_probability:
                self._late.append((time.monotonic() + f.late_s, frame))
                continue
            self._emit(frame)
            if f.duplicate_probability and rng.random() < f.duplicate_probability:
                self._emit(frame)
        if f.unknown_id_probability and rng.random() < f.unknown_id_probability:
            self._emit(protocol.RawFrame(protocol.can_id(UNKNOWN_COMMAND_ID, self.hand_id), bytes(8)))

    def _send_due_late(self) -> None:
        if not self._late:
            return
        now = time.monotonic()
        due = [frame for t, frame in self._late if t <= now]
        self._late = [(t, frame) for t, frame in self._late if t > now]
        for frame in due:
            self._emit(frame)

    def _emit(self, frame: protocol.RawFrame) -> None:
        if not self.faults.silent:
            _can.send(self.bus, frame)

    # -- real time ----------------------------------------------------------------------------
    def _run(self) -> None:
        next_tick = time.monotonic()
        while not self._stop.is_set():
            period = (self.position_period_ms or 3) / 1000.0
            next_tick += period
            while (remaining := next_tick - time.monotonic()) > 0 and not self._stop.is_set():
                self.service(timeout=min(remaining, 0.001) if self._late else remaining)
            try:
                self.tick_times.append(time.perf_counter())
                self.tick()
            except can.CanError as err:
                logger.warning("emulator send failed: %s", err)
            if time.monotonic() - next_tick > 10 * period:
                next_tick = time.monotonic()  # fell far behind (debugger, overload): resync

    def run_lockstep(self, cycles: int, timeout: float = 1.0) -> float:
        """As fast as the other side answers: send a cycle's positions, wait for its four
        SET_TORQUE frames, repeat. Returns the wall time (s) ``cycles`` took."""
        start = time.perf_counter()
        for _ in range(cycles):
            wanted = self.torque_frames + protocol.N_FINGERS
            self.tick()
            deadline = time.monotonic() + timeout
            while self.torque_frames < wanted:
                if time.monotonic() > deadline:
                    raise DeviceTimeoutError(f"no torque reply within {timeout} s in lockstep")
                message = self.bus.recv(timeout=timeout)
                if message is not None:
                    self._handle(_can.from_message(message))
        return time.perf_counter() - start


# -- software in the loop -------------------------------------------------------------------------
class _CycleCounter(Protocol):
    """The driver side as the lockstep sees it: how many cycles it finished, and a way to wait."""

    def wait_cycle(self, timeout: float = 1.0, after: int | None = None) -> bool: ...

    @property
    def diagnostics(self) -> _HasCycles: ...


class _HasCycles(Protocol):
    cycles: int


class LockstepTimebase:
    """A rig timebase for software in the loop: the emulator's physics is the clock.

    ``tick(period)`` runs as many of the emulator's position cycles as fit in ``period`` (the
    remainder carries over, so 10 ms ticks over 3 ms cycles average out), and after each cycle
    waits until the driver has received it and answered, so the run is deterministic however
    slow the computer is.
    """

    def __init__(self, emulator: AllegroCanEmulator, hand: _CycleCounter, timeout: float = 2.0) -> None:
        self.emulator, self.hand, self.timeout = emulator, hand, timeout
        self._debt = 0.0

    def now(self) -> float:
        now = getattr(self.emulator.plant, "now", None)
        return float(now()) if callable(now) else self.emulator.cycles * (self.emulator.position_period_ms or 3) / 1000.0

    def tick(self, period: float) -> None:
        cycle = (self.emulator.position_period_ms or 3) / 1000.0
        self._debt += period
        while self._debt >= cycle / 2:
            self._debt -= cycle
            self.emulator.service()
            before = self.hand.diagnostics.cycles
            self.emulator.tick()
            if self.emulator.position_period_ms and not self.hand.wait_cycle(self.timeout, after=before):
                raise DeviceTimeoutError(f"the driver did not answer an emulator cycle within {self.timeout} s")
        self.emulator.service()


class SoftwareInTheLoop:
    """A rig whose hand is the real CAN driver, talking to this emulator over a virtual bus,
    backed by the same MuJoCo world as the rig's other devices. Build with
    :func:`software_in_the_loop`; close it (or use ``with``) to close rig and emulator."""

    def __init__(self, rig: object, emulator: AllegroCanEmulator) -> None:
        self.rig = rig
        self.emulator = emulator

    def close(self) -> None:
        try:
            self.rig.close()  # type: ignore[attr-defined]
        finally:
            self.emulator.close()

    def __enter__(self) -> SoftwareInTheLoop:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def software_in_the_loop(rig_config: dict[str, object], channel: str = "allegro-sil") -> SoftwareInTheLoop:
    """Build and connect a software-in-the-loop rig.

    Args:
        rig_config: a rig configuration (e.g. ``seed_rig_config()``); its ``hand`` section is
            replaced by the CAN driver on the virtual bus and ``sim.hand_drive`` set to torque.
        channel: the virtual CAN channel (unique per process if several run at once).

    The rig is connected, not active; ``rig.tick()`` runs the emulator in lockstep with the
    driver (:class:`LockstepTimebase`).
    """
    from handsdk.backends import RigResources, backend_class
    from handsdk.config import parse_rig_config
    from handsdk.rig import Rig
    from handsdk.sim.backends import shared_world

    data: dict[str, Any] = dict(rig_config)
    sim: dict[str, Any] = dict(data.get("sim") or {})
    data["sim"] = {**sim, "hand_drive": "torque"}
    data["hand"] = {"backend": "allegro_can", "interface": "virtual", "channel": channel,
                    "foreign_listen_s": 0.0}
    config = parse_rig_config(data)
    resources = RigResources(config=config)
    world = shared_world(resources)  # first, so every device (the driver too) runs on its clock
    emulator = AllegroCanEmulator(channel=channel, plant=world, seed=config.sim.seed)
    devices: dict[tuple[str, str], Any] = {
        (role, name): backend_class(role, cfg.backend).from_config(name or role, cfg, resources)  # type: ignore[attr-defined]
        for role, name, cfg in config.devices()}
    resources.timebase = LockstepTimebase(emulator, devices[("hand", "")])
    rig = Rig(config, devices, resources)
    emulator.start()  # real time while the driver handshakes, then lockstep
    try:
        rig.connect()
    except BaseException:
        emulator.close()
        raise
    finally:
        emulator.stop()
    return SoftwareInTheLoop(rig, emulator)
