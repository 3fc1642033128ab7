"""A twendy-bridge controller backed by the MuJoCo TWENDY-ONE, with fault injection.

It speaks ``docs/protocols/twendy-bridge.md`` on a UDP socket: one session at a time (a second
host gets BUSY), a STATE every period, targets to the model's servos while enabled, the servo
off (the measured posture held) on BYE, on ENABLE 0, on an over-limit target and when the host
falls silent for the watchdog. Faults (:class:`BridgeFaults`) drop, delay (send out of order)
or garble STATE datagrams, fall silent (disconnect), or report OVER_LIMIT.

Real time: a thread steps the world by one period per period of the wall clock.
"""

from __future__ import annotations

import logging
import os
import socket
import threading
import time
from dataclasses import dataclass

import numpy as np

from handsdk.drivers.twendy_bridge import protocol as p
from handsdk.interfaces.errors import ProtocolError
from handsdk.sim.twendy_world import TwendySimConfig, TwendyWorld

logger = logging.getLogger(__name__)


@dataclass
class BridgeFaults:
    """What the emulator does wrong, switchable while it runs."""

    drop_probability: float = 0.0  # a STATE is not sent
    late_probability: float = 0.0  # a STATE is held back and sent after the next one
    garbage_probability: float = 0.0  # random bytes instead of a STATE
    disconnect: bool = False  # nothing is sent or answered any more
    over_limit: bool = False  # STATE reports OVER_LIMIT and the servo stops


class TwendyBridgeEmulator:
    """Args:
        host, port: where to listen (port 0: a free one; see :attr:`address`).
        world: the plant (default: a fresh :class:`TwendyWorld`).
        watchdog_s: host silence after which the servo stops.
    """

    def __init__(self, host: str = "127.0.0.1", port: int = 0, world: TwendyWorld | None = None,
                 watchdog_s: float = 0.2, seed: int = 0) -> None:
        self.world = world or TwendyWorld(TwendySimConfig(seed=seed))
        self.period = self.world.config.control_period
        self.watchdog_s = watchdog_s
        self.faults = BridgeFaults()
        self.rng = np.random.default_rng(seed)
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.bind((host, port))
        self._sock.setblocking(False)
        self._peer: tuple[str, int] | None = None
        self._session = 0
        self._seq = 0
        self._last_rx = 0.0
        self._enabled = False
        self._status = p.Status.NONE
        self._held_back: bytes | None = None
        self._running = False
        self._thread: threading.Thread | None = None
        self.states_sent = 0
        self.commands = 0
        self.refused = 0

    @property
    def address(self) -> tuple[str, int]:
        host, port = self._sock.getsockname()[:2]
        return str(host), int(port)

    @property
    def enabled(self) -> bool:
        return self._enabled

    def start(self) -> TwendyBridgeEmulator:
        self._running = True
        self._thread = threading.Thread(target=self._run, name="twendy-bridge-emulator", daemon=True)
        self._thread.start()
        return self

    def close(self) -> None:
        self._running = False
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self._sock.close()

    def __enter__(self) -> TwendyBridgeEmulator:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- the controller's loop ---------------------------------------------------------------
    def _run(self) -> None:
        next_tick = time.monotonic()
        while self._running:
            self._drain()
            now = time.monotonic()
            if self._peer is not None and now - self._last_rx > self.watchdog_s and self._enabled:
                self._servo_off(p.Status.WATCHDOG)
                self._error(p.ErrorCode.WATCHDOG, f"no datagram for {self.watchdog_s} s")
            if self.faults.over_limit and not self._status & p.Status.OVER_LIMIT:
                self._servo_off(p.Status.OVER_LIMIT)
            self.world.tick(self.period)
            if self._peer is not None:
                self._send_state()
            next_tick += self.period
            delay = next_tick - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            else:
                next_tick = time.monotonic()

    def _servo_off(self, reason: p.Status = p.Status.NONE) -> None:
        self._enabled = False
        self._status = (self._status & ~p.Status.ENABLED) | reason
        self.world.set_motor_targets(self.world.motor_positions())

    def _drain(self) -> None:
        while True:
            try:
                raw, addr = self._sock.recvfrom(4096)
            except (BlockingIOError, OSError):
                return
            if self.faults.disconnect:
                continue
            try:
                d = p.decode(raw)
            except ProtocolError as err:
                self._reply(addr, p.MsgType.ERROR, p.pack_error(p.ErrorCode.BAD_DATAGRAM, str(err)))
                continue
            self._handle(d, addr)

    def _handle(self, d: p.Datagram, addr: tuple[str, int]) -> None:
        if d.type is p.MsgType.HELLO:
            if self._peer is not None and self._peer != addr:
                self._reply(addr, p.MsgType.ERROR, p.pack_error(p.ErrorCode.BUSY, f"session held by {self._peer[0]}"))
                return
            self._peer, self._session, self._last_rx = addr, int.from_bytes(os.urandom(4), "little"), time.monotonic()
            self._status = p.Status.NONE
            welcome = p.Welcome(p.N_MOTORS, p.N_JOINTS, p.N_SPRINGS, p.N_SKIN, self.period, "twendy_one_emu")
            self._reply(addr, p.MsgType.WELCOME, p.pack_welcome(welcome))
            return
        if addr != self._peer or d.session != self._session:
            self._reply(addr, p.MsgType.ERROR, p.pack_error(p.ErrorCode.NO_SESSION, "no session; send HELLO"))
            return
        self._last_rx = time.monotonic()
        if d.type is p.MsgType.ENABLE:
            if p.ENABLE.unpack(d.payload)[0]:
                if not self._status & (p.Status.OVER_LIMIT | p.Status.FAULT):
                    self._enabled = True
                    self._status = (self._status & ~p.Status.WATCHDOG) | p.Status.ENABLED
            else:
                self._servo_off()
        elif d.type is p.MsgType.COMMAND:
            self._command(p.unpack_command(d.payload))
        elif d.type is p.MsgType.BYE:
            self._servo_off()
            self._peer = None

    def _command(self, targets: np.ndarray) -> None:
        if not self._enabled:
            self.refused += 1
            self._error(p.ErrorCode.NOT_ENABLED, "servo is off")
            return
        spec = self.world.hand_spec
        if not np.all(np.isfinite(targets)) or np.any(targets < spec.lower) or np.any(targets > spec.upper):
            self.refused += 1
            self._servo_off(p.Status.OVER_LIMIT)
            self._error(p.ErrorCode.OVER_LIMIT, "target outside the motor limits")
            return
        self.commands += 1
        self.world.set_motor_targets(targets)

    # -- sending -----------------------------------------------------------------------------
    def _reply(self, addr: tuple[str, int], kind: p.MsgType, payload: bytes) -> None:
        if self.faults.disconnect:  # a cut cable: nothing goes out
            return
        self._seq += 1
        raw = p.encode(p.Datagram(kind, self._session, self._seq, self.world.time, payload))
        try:
            self._sock.sendto(raw, addr)
        except OSError:
            logger.debug("twendy-bridge emulator: send to %s failed", addr)

    def _error(self, code: p.ErrorCode, text: str) -> None:
        if self._peer is not None:
            self._reply(self._peer, p.MsgType.ERROR, p.pack_error(code, text))

    def _send_state(self) -> None:
        f = self.faults
        if f.disconnect or self._peer is None:
            return
        w = self.world
        state = p.State(w.motor_positions(), w.motor_velocities(), w.motor_torques(), w.spring_displacements(),
                        np.array([np.concatenate(w.wrench(finger)) for finger in ("index", "middle", "little", "thumb")]),
                        w.skin_counts()[:, 2], self._status)
        self._seq += 1
        raw = p.encode(p.Datagram(p.MsgType.STATE, self._session, self._seq, w.time, p.pack_state(state)))
        r = self.rng.random(3)
        if r[0] < f.drop_probability:
            return
        if r[1] < f.garbage_probability:
            raw = bytes(self.rng.integers(0, 256, len(raw), dtype=np.uint8))
        if r[2] < f.late_probability and self._held_back is None:
            self._held_back = raw
            return
        self._sock.sendto(raw, self._peer)
        self.states_sent += 1
        if self._held_back is not None:
            self._sock.sendto(self._held_back, self._peer)
            self._held_back = None
