"""The twendy-bridge client: the TWENDY-ONE hand, its skin and fingertip F/T over one UDP session.

One :class:`BridgeLink` per controller holds the session (HELLO/WELCOME), a receive thread that
keeps the newest STATE and sends heartbeats, and the safety below the API:

* targets pass the Hand's target guard (limits, ``max_step`` per command: the rate limit of
  :mod:`handsdk.control.safety`) and are checked finite and in range again before packing;
* watchdog: no valid STATE within ``state_timeout_s`` faults the link, stops the servo and the
  next ``read()`` raises :class:`DeviceTimeoutError`;
* garbage (``max_bad_datagrams`` undecodable datagrams in a row), a status with OVER_LIMIT or
  FAULT, or an ERROR from the controller fault the link and stop the servo;
* late datagrams (sequence not newer than the newest) are dropped and counted;
* a controller that already serves another host answers BUSY: :class:`HandInUseError`;
* every exit stops: ``deactivate``/``close``, the context manager, interpreter exit (atexit).
"""

from __future__ import annotations

import atexit
import logging
import socket
import threading
import time
import weakref
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import Field

from handsdk.config import DeviceConfig
from handsdk.drivers.twendy_bridge import protocol as p
from handsdk.hands import twendy_one as t1
from handsdk.interfaces import (
    ConfigurationError,
    DeviceFaultError,
    DeviceNotFoundError,
    DeviceTimeoutError,
    ForceTorque,
    Hand,
    HandState,
    JointTarget,
    ProtocolError,
    RawTactile,
    SafetyLimitError,
    TactileArray,
    Wrench,
)
from handsdk.layouts import load_layout

logger = logging.getLogger(__name__)

_OPEN_LINKS: weakref.WeakSet[BridgeLink] = weakref.WeakSet()


@atexit.register
def _stop_open_links() -> None:
    """Interpreter exit: servo off on every session still open."""
    for link in list(_OPEN_LINKS):
        link.close()


class HandInUseError(DeviceFaultError):
    """Another host already holds the controller's session; we refuse to fight it."""


class TwendyBridgeConfig(DeviceConfig):
    backend: Literal["twendy_bridge"] = "twendy_bridge"
    host: str = Field("127.0.0.1", description="the controller's address")
    port: int = Field(p.DEFAULT_PORT, gt=0, lt=65536)
    state_timeout_s: float = Field(0.1, gt=0, le=2.0, description="no STATE for this long faults and stops")
    connect_timeout_s: float = Field(1.0, gt=0)
    heartbeat_s: float = Field(0.02, gt=0, description="heartbeat period while no command is sent")
    max_bad_datagrams: int = Field(5, ge=1, description="undecodable datagrams in a row that fault the link")
    max_step: float = Field(0.05, gt=0, le=0.5, description="rad per command the safety layer lets through")
    model: dict[str, float] = Field(default_factory=dict, description="overrides of the hand's limits "
                                    "(handsdk.hands.twendy_one.FACTS), as configured on the controller")


@dataclass
class LinkCounters:
    states: int = 0
    late: int = 0
    bad: int = 0
    errors: int = 0


class BridgeLink:
    """One session with a twendy-bridge controller, shared by the devices that read it."""

    def __init__(self, config: TwendyBridgeConfig) -> None:
        self.config = config
        self.counters = LinkCounters()
        self.fault: str | None = None
        self._sock: socket.socket | None = None
        self._session = 0
        self._seq = 0
        self._lock = threading.Lock()
        self._newest: tuple[p.State, float, int] | None = None
        self._thread: threading.Thread | None = None
        self._running = False
        self._users = 0
        self._last_send = 0.0
        self.welcome: p.Welcome | None = None

    # -- lifecycle -------------------------------------------------------------------------
    def acquire(self) -> None:
        """Open the session on the first user."""
        if self._users == 0:
            self._open()
        self._users += 1

    def release(self) -> None:
        self._users = max(0, self._users - 1)
        if self._users == 0:
            self.close()

    def _open(self) -> None:
        c = self.config
        self.fault = None
        self.counters = LinkCounters()
        self._newest = None
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.settimeout(c.connect_timeout_s)
        try:
            sock.connect((c.host, c.port))
        except OSError as err:
            sock.close()
            raise DeviceNotFoundError(f"twendy-bridge controller at {c.host}:{c.port}: {err}") from err
        self._sock = sock
        deadline = time.monotonic() + c.connect_timeout_s
        self._send(p.MsgType.HELLO)
        while True:
            try:
                d = p.decode(sock.recv(4096))
            except (TimeoutError, OSError) as err:
                self._drop_socket()
                raise DeviceNotFoundError(f"no twendy-bridge controller answers at {c.host}:{c.port}") from err
            except ProtocolError:
                if time.monotonic() > deadline:
                    self._drop_socket()
                    raise
                continue
            if d.type is p.MsgType.ERROR:
                code, text = p.unpack_error(d.payload)
                self._drop_socket()
                if code == p.ErrorCode.BUSY:
                    raise HandInUseError(f"twendy-bridge controller at {c.host}:{c.port} serves another host ({text})")
                raise DeviceFaultError(f"twendy-bridge controller refused the session: {text} (code {code})")
            if d.type is p.MsgType.WELCOME:
                break
            if time.monotonic() > deadline:
                self._drop_socket()
                raise DeviceTimeoutError(f"twendy-bridge controller at {c.host}:{c.port} sent no WELCOME")
        w = p.unpack_welcome(d.payload)
        expected = (p.N_MOTORS, p.N_JOINTS, p.N_SPRINGS, p.N_SKIN)
        if (w.n_motors, w.n_joints, w.n_springs, w.n_skin) != expected:
            self._drop_socket()
            raise ProtocolError(f"controller reports {w}, this driver speaks {expected}")
        self.welcome, self._session = w, d.session
        sock.settimeout(min(0.02, c.state_timeout_s / 2))
        self._running = True
        self._thread = threading.Thread(target=self._receive, name="twendy-bridge-rx", daemon=True)
        self._thread.start()
        _OPEN_LINKS.add(self)

    def close(self) -> None:
        """Servo off, BYE, and the socket closed; safe to call again."""
        if self._sock is None:
            return
        try:
            self._send(p.MsgType.ENABLE, p.ENABLE.pack(0))
            self._send(p.MsgType.BYE)
        except OSError:
            logger.warning("twendy-bridge: could not send the stop on close")
        self._running = False
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=1.0)
        self._drop_socket()
        self._users = 0
        _OPEN_LINKS.discard(self)

    def _drop_socket(self) -> None:
        if self._sock is not None:
            self._sock.close()
        self._sock = None

    # -- sending ---------------------------------------------------------------------------
    def _send(self, kind: p.MsgType, payload: bytes = b"") -> None:
        sock = self._sock
        if sock is None:
            raise DeviceFaultError("twendy-bridge link is closed")
        with self._lock:
            self._seq += 1
            raw = p.encode(p.Datagram(kind, self._session, self._seq, time.monotonic(), payload))
        sock.send(raw)
        self._last_send = time.monotonic()

    def enable(self, on: bool) -> None:
        self._send(p.MsgType.ENABLE, p.ENABLE.pack(1 if on else 0))

    def stop(self) -> None:
        """Servo off now (the controller holds nothing; the fingers go limp against their springs)."""
        try:
            self._send(p.MsgType.ENABLE, p.ENABLE.pack(0))
        except (OSError, DeviceFaultError):
            logger.warning("twendy-bridge: stop could not be sent")

    def command(self, targets: np.ndarray) -> None:
        if self.fault is not None:
            raise DeviceFaultError(f"twendy-bridge link faulted: {self.fault}")
        self._send(p.MsgType.COMMAND, p.pack_command(targets))

    def _fault(self, reason: str) -> None:
        if self.fault is None:
            logger.warning("twendy-bridge fault: %s; stopping", reason)
            self.fault = reason
            self.stop()

    # -- receiving -------------------------------------------------------------------------
    def _receive(self) -> None:
        bad_in_a_row = 0
        while self._running and self._sock is not None:
            now = time.monotonic()
            if now - self._last_send > self.config.heartbeat_s:
                try:
                    self._send(p.MsgType.HEARTBEAT)
                except (OSError, DeviceFaultError):
                    pass
            newest = self._newest
            if newest is not None and now - newest[1] > self.config.state_timeout_s:
                self._fault(f"no STATE for {now - newest[1]:.3f} s (watchdog {self.config.state_timeout_s} s)")
            try:
                raw = self._sock.recv(4096)
            except TimeoutError:
                continue
            except OSError as err:
                if self._running:
                    self._fault(f"socket error {err}")
                return
            try:
                d = p.decode(raw)
                if d.session != self._session:
                    raise ProtocolError(f"datagram for session {d.session}, ours is {self._session}")
            except ProtocolError as err:
                self.counters.bad += 1
                bad_in_a_row += 1
                if bad_in_a_row >= self.config.max_bad_datagrams:
                    self._fault(f"{bad_in_a_row} bad datagrams in a row ({err})")
                continue
            bad_in_a_row = 0
            self._handle(d)

    def _handle(self, d: p.Datagram) -> None:
        if d.type is p.MsgType.ERROR:
            code, text = p.unpack_error(d.payload)
            self.counters.errors += 1
            self._fault(f"controller error {code}: {text}")
        elif d.type is p.MsgType.STATE:
            newest = self._newest
            if newest is not None and d.sequence <= newest[2]:
                self.counters.late += 1
                return
            state = p.unpack_state(d.payload)
            if state.status & (p.Status.OVER_LIMIT | p.Status.FAULT | p.Status.WATCHDOG):
                self._fault(f"controller status {state.status!r}")
            self.counters.states += 1
            self._newest = (state, time.monotonic(), d.sequence)

    def newest(self, what: str) -> tuple[p.State, float]:
        """The newest STATE and when it arrived (monotonic s).

        Raises:
            DeviceFaultError: the link faulted (garbage, controller status or error).
            DeviceTimeoutError: no STATE within the watchdog.
        """
        if self.fault is not None:
            if self.fault.startswith("no STATE"):
                raise DeviceTimeoutError(f"{what}: {self.fault}; the servo was stopped")
            raise DeviceFaultError(f"{what}: {self.fault}; the servo was stopped")
        newest = self._newest
        deadline = time.monotonic() + self.config.state_timeout_s
        while newest is None:
            if time.monotonic() > deadline:
                self._fault(f"no STATE for {self.config.state_timeout_s} s after connecting")
                raise DeviceTimeoutError(f"{what}: no STATE from the controller; the servo was stopped")
            time.sleep(0.001)
            newest = self._newest
        age = time.monotonic() - newest[1]
        if age > self.config.state_timeout_s:
            self._fault(f"no STATE for {age:.3f} s (watchdog {self.config.state_timeout_s} s)")
            raise DeviceTimeoutError(f"{what}: no STATE for {age:.3f} s; the servo was stopped")
        return newest[0], newest[1]


def shared_link(resources: Any, config: TwendyBridgeConfig) -> BridgeLink:
    key = f"twendy_bridge:{config.host}:{config.port}"
    link: BridgeLink = resources.get_or_create(key, lambda: BridgeLink(config))
    return link


class TwendyBridgeHand(Hand):
    """The TWENDY-ONE hand over twendy-bridge: 13 motor targets in, motors, springs, joints out."""

    backend: ClassVar[str] = "twendy_bridge"
    Config = TwendyBridgeConfig

    def __init__(self, name: str = "hand", config: TwendyBridgeConfig | None = None,
                 link: BridgeLink | None = None) -> None:
        self.config = config or TwendyBridgeConfig()
        spec = t1.twendy_one_spec(t1.twendy_parameters(self.config.model))
        spec = type(spec)(**{**spec.__dict__, "max_step": self.config.max_step})
        super().__init__(name, spec)
        self.link = link or BridgeLink(self.config)

    @classmethod
    def from_config(cls, name: str, config: TwendyBridgeConfig, resources: Any) -> TwendyBridgeHand:
        return cls(name, config, shared_link(resources, config))

    def _connect(self) -> None:
        self.link.acquire()
        try:
            self.link.newest(self.label)
        except Exception:
            self.link.release()
            raise

    def _close(self) -> None:
        self.link.release()

    def _activate(self) -> None:
        self.link.enable(True)

    def _deactivate(self) -> None:
        self.link.stop()

    def _read(self) -> HandState:
        try:
            state, arrived = self.link.newest(self.label)
        except DeviceFaultError as err:
            self._set_fault(str(err))
            raise
        return HandState(arrived, self.name, state.motors, state.velocities, state.torques,
                         spring_displacements=state.springs)

    def _send(self, target: JointTarget) -> JointTarget:
        q = target.positions
        if np.any(q < self.spec.lower) or np.any(q > self.spec.upper):  # the guard clamps; belt and braces
            raise SafetyLimitError(f"{self.label}: a target outside the motor limits reached the driver; "
                                   "nothing was sent")
        try:
            self.link.command(q)
        except DeviceFaultError as err:
            self._set_fault(str(err))
            raise
        return target


class TwendyBridgeSensorConfig(DeviceConfig):
    backend: Literal["twendy_bridge"] = "twendy_bridge"
    host: str = "127.0.0.1"
    port: int = Field(p.DEFAULT_PORT, gt=0, lt=65536)
    fingertip: Literal["index", "middle", "little", "thumb", ""] = Field("", description="F/T: which fingertip")


def _sensor_link(resources: Any, config: TwendyBridgeSensorConfig) -> BridgeLink:
    hand_cfg = TwendyBridgeConfig(host=config.host, port=config.port)
    return shared_link(resources, hand_cfg)


class _OnTheLink:
    """A sensor device that reads the session its link holds (opened by the first user)."""

    link: BridgeLink

    def _connect(self) -> None:
        self.link.acquire()

    def _close(self) -> None:
        self.link.release()


class TwendyBridgeSkin(_OnTheLink, TactileArray):
    """The 241 skin sensors as the controller streams them (8-bit counts in the z channel)."""

    backend: ClassVar[str] = "twendy_bridge"
    Config = TwendyBridgeSensorConfig

    def __init__(self, name: str, link: BridgeLink) -> None:
        super().__init__(name, load_layout("twendy_one_skin_241"))
        self.link = link

    @classmethod
    def from_config(cls, name: str, config: TwendyBridgeSensorConfig, resources: Any) -> TwendyBridgeSkin:
        return cls(name, _sensor_link(resources, config))

    def _read(self) -> RawTactile:
        state, arrived = self.link.newest(self.label)
        counts = np.zeros((p.N_SKIN, 3))
        counts[:, 2] = state.skin
        return RawTactile(arrived, counts)

    def _wait_next(self) -> None:
        time.sleep(0.01)


class TwendyBridgeForceTorque(_OnTheLink, ForceTorque):
    """A fingertip's 6-axis F/T sensor as the controller streams it (fingertip frame)."""

    backend: ClassVar[str] = "twendy_bridge"
    Config = TwendyBridgeSensorConfig

    def __init__(self, name: str, link: BridgeLink, fingertip: str) -> None:
        super().__init__(name)
        if fingertip not in t1.FINGERS:
            raise ConfigurationError(f"F/T {name!r}: fingertip must be one of {t1.FINGERS}, got {fingertip!r}")
        self.link = link
        self.fingertip = fingertip

    @classmethod
    def from_config(cls, name: str, config: TwendyBridgeSensorConfig, resources: Any) -> TwendyBridgeForceTorque:
        return cls(name, _sensor_link(resources, config), config.fingertip or name)

    def _read(self) -> Wrench:
        state, arrived = self.link.newest(self.label)
        w = state.wrenches[t1.FINGERS.index(self.fingertip)]
        return Wrench(arrived, self.name, w[:3], w[3:], frame=f"{self.fingertip}_ft")
