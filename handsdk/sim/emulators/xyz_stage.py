"""Emulators of a Zaber ASCII stage and a GRBL gantry on pseudo-terminals.

Both share a three-axis motion model (travel time at a set speed, travel limits, homing) and speak
their protocol through the tables in :mod:`handsdk.drivers.xyz_stage.zaber` and
:mod:`handsdk.drivers.xyz_stage.grbl`, so driver and emulator use one description of the wire.
Facts and their sources are in those modules and in reference/stage_twendy.md A.2-A.3, A.6.

Faults on demand: lost replies, rejected commands (Zaber ``RJ``, Grbl ``error:N``), fault flags,
alarms, garbage lines, unplug/replug (a replugged Grbl reboots: welcome line, Alarm, position lost).

>>> emulator = GrblEmulator(); emulator.start()
>>> emulator.path.endswith("ttyGRBL0")
True
>>> emulator.close()
"""

from __future__ import annotations

import logging
import re
import threading
import time

import numpy as np

from handsdk.drivers.xyz_stage import grbl, zaber
from handsdk.interfaces.errors import ProtocolError
from handsdk.interfaces.samples import FloatArray
from handsdk.sim.emulators._pty import PtyDevice

logger = logging.getLogger(__name__)


class AxesModel:
    """Three axes moving in straight lines at ``speed`` (m/s) inside ``[0, travel]`` (m).

    Each axis keeps its own move (a Zaber device moves its axes independently); a coordinated move
    (:meth:`move`) gives every axis the duration of the longest one, as a G-code line does.
    """

    def __init__(self, travel: float = 0.05, speed: float = 0.05) -> None:
        self.travel = travel
        self.speed = speed
        self.homed = False
        self._start = np.zeros(3)
        self._target = np.zeros(3)
        self._t0 = np.zeros(3)
        self._t1 = np.zeros(3)

    def position(self, now: float) -> FloatArray:
        span = self._t1 - self._t0
        fraction = np.where(span > 0, np.clip((now - self._t0) / np.where(span > 0, span, 1.0), 0.0, 1.0), 1.0)
        return self._start + fraction * (self._target - self._start)

    def is_busy(self, now: float, axis: int | None = None) -> bool:
        ends = self._t1 if axis is None else self._t1[axis : axis + 1]
        return bool(np.any(now < ends))

    def in_travel(self, target: FloatArray) -> bool:
        return bool(np.all(target >= -1e-12) and np.all(target <= self.travel + 1e-12))

    def move(self, target: FloatArray, now: float) -> None:
        """A coordinated move of all axes."""
        start = self.position(now)
        duration = float(np.max(np.abs(target - start))) / self.speed
        self._start, self._target = start, np.array(target, dtype=np.float64)
        self._t0[:], self._t1[:] = now, now + duration

    def move_axis(self, axis: int, value: float, now: float) -> None:
        """Move one axis; the others go on with their own moves."""
        start = self.position(now)
        self._start[axis], self._target[axis] = start[axis], value
        self._t0[axis], self._t1[axis] = now, now + abs(value - start[axis]) / self.speed

    def stop(self, now: float) -> None:
        self._start = self._target = self.position(now)
        self._t1[:] = now


class _LineEmulator:
    """A pty, a thread that reads host lines and answers them, and the shared motion model."""

    line_ending = b"\r\n"

    def __init__(self, name: str, travel: float, speed: float) -> None:
        self.device = PtyDevice(name)
        self.axes = AxesModel(travel, speed)
        self.lines_received = 0
        self._drop_replies = 0
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._rx = bytearray()

    @property
    def path(self) -> str:
        return self.device.path

    def drop_replies(self, n: int = 1) -> None:
        """Swallow the next ``n`` replies (lost replies)."""
        with self._lock:
            self._drop_replies += n

    def send_garbage(self, text: str = "\x07#$%garbage") -> None:
        self.device.write(text.encode("latin-1") + self.line_ending)

    def unplug(self) -> None:
        self.device.unplug()

    def replug(self) -> None:
        self.device.replug()

    def start(self) -> None:
        if self._thread is None:
            self._stop.clear()
            self._thread = threading.Thread(target=self._run, name=type(self).__name__, daemon=True)
            self._thread.start()

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        self.device.close()

    def _reply(self, data: bytes) -> None:
        with self._lock:
            if self._drop_replies:
                self._drop_replies -= 1
                return
        self.device.write(data)

    def _run(self) -> None:
        while not self._stop.is_set():
            data = self.device.read(0.01)
            self._on_bytes(data)
            self._tick(time.monotonic())

    def _on_bytes(self, data: bytes) -> None:
        self._rx += data
        self._process_lines()

    def _process_lines(self, max_lines: int | None = None) -> None:
        done = 0
        while max_lines is None or done < max_lines:
            cut = min((i for i in (self._rx.find(b"\n"), self._rx.find(b"\r")) if i >= 0), default=-1)
            if cut < 0:
                return
            line = self._rx[:cut].decode("ascii", errors="replace").strip()
            del self._rx[: cut + 1]
            if line:
                done += 1
                self.lines_received += 1
                self._on_line(line, time.monotonic())

    def _on_line(self, line: str, now: float) -> None:
        raise NotImplementedError

    def _tick(self, now: float) -> None:
        """Called every loop: finish timed actions."""


class ZaberEmulator(_LineEmulator):
    """Zaber ASCII devices 1..3 (one axis each) or one device with axes 1..3 (``one_controller``).

    Positions in microsteps of ``microstep`` m; ``WR`` (no reference position) until homed; an
    ``!`` alert when a move ends if ``alerts`` is on.
    """

    def __init__(self, travel: float = 0.05, speed: float = 0.05, microstep: float = 0.49609375e-6,
                 one_controller: bool = False, alerts: bool = False, name: str = "ttyZABER0") -> None:
        super().__init__(name, travel, speed)
        self.microstep = microstep
        self.alerts = alerts
        self.addresses = [(1, 1), (1, 2), (1, 3)] if one_controller else [(1, 1), (2, 1), (3, 1)]
        self.warnings = ["--"] * 3  # injected per-axis flags (faults)
        self.homed = [False] * 3
        self._reject_next = 0
        self._was_busy = [False] * 3
        self.device_reply_id: list[int | None] = [None] * 3

    def inject_flag(self, axis_index: int, flag: str) -> None:
        """Raise a warning flag (``FS`` stalled, ``FH`` e-stop...) on axis 0..2."""
        self.warnings[axis_index] = flag

    def replug(self) -> None:
        """Power cycle: the devices lose their reference position."""
        super().replug()
        self.homed = [False] * 3

    def reject_next(self, n: int = 1) -> None:
        """Answer the next ``n`` commands with ``RJ ... BADCOMMAND``."""
        self._reject_next += n

    def _flag(self, index: int) -> str:
        if self.warnings[index] != "--":
            return self.warnings[index]
        return "--" if self.homed[index] else "WR"

    def _on_line(self, line: str, now: float) -> None:
        try:
            command = zaber.ZaberCommand.parse(line)
        except ProtocolError:
            return  # a bad checksum or garbage: a real device stays silent
        checksum = ":" in line
        devices = sorted({d for d, _ in self.addresses if command.device in (0, d)})
        for device in devices:
            axes = [i for i, (d, a) in enumerate(self.addresses)
                    if d == device and command.axis in (0, a)]
            if command.axis == 0:  # device scope: one reply for all its axes
                self._answer(device, 0, axes, command, now, checksum)
            else:
                for index in axes:
                    self._answer(device, command.axis, [index], command, now, checksum)

    def _act(self, index: int, words: list[str], now: float) -> tuple[bool, str]:
        """Do one command on one axis; (accepted, data)."""
        if words[:2] == ["get", "pos"]:
            return True, str(round(self.axes.position(now)[index] / self.microstep))
        if words[:1] == ["home"]:
            self.axes.move_axis(index, 0.0, now)
            self.homed[index] = True
        elif words[:2] in (["move", "abs"], ["move", "rel"]) and len(words) == 3:
            return self._move(index, words[1], words[2], now)
        elif words[:1] == ["stop"]:
            self.axes.stop(now)
        elif words[:2] == ["warnings", "clear"]:
            self.warnings[index] = "--"
        elif words[:2] == ["tools", "echo"]:
            return True, " ".join(words[2:]) or "0"
        elif words:
            return False, "BADCOMMAND"
        return True, "0"

    def _answer(self, device: int, axis: int, indices: list[int], command: zaber.ZaberCommand, now: float,
                checksum: bool) -> None:
        words = command.text.split()
        if self._reject_next:
            self._reject_next -= 1
            results = [(False, "BADCOMMAND")]
        else:
            results = [self._act(index, words, now) for index in indices]
        ok = all(r[0] for r in results)
        data = next((d for good, d in results if not good), None) or " ".join(d for _, d in results)
        if words[:2] != ["get", "pos"] and ok:
            data = results[0][1]
        busy = any(self.axes.is_busy(now, index) for index in indices)
        for index in indices:
            self._was_busy[index] = self.axes.is_busy(now, index)
        flag = next((f for f in (self._flag(i) for i in indices) if f != "--"), "--")
        reply = zaber.ZaberReply("reply", device, axis, command.message_id, ok, busy, flag, data)
        self._reply(reply.encode(checksum))

    def _move(self, index: int, mode: str, value: str, now: float) -> tuple[bool, str]:
        try:
            steps = int(value)
        except ValueError:
            return False, "BADDATA"
        target = self.axes.position(now)
        if mode == "abs":
            target[index] = steps * self.microstep
        else:
            target[index] += steps * self.microstep
        if not self.axes.in_travel(target) or self.warnings[index].startswith("F"):
            return False, "BADDATA"
        self.axes.move_axis(index, float(target[index]), now)
        return True, "0"

    def _tick(self, now: float) -> None:
        if not self.alerts:
            return
        for index, (device, axis) in enumerate(self.addresses):
            if self._was_busy[index] and not self.axes.is_busy(now, index):
                self._was_busy[index] = False
                self.device.write(zaber.ZaberReply("alert", device, axis, warning=self._flag(index)).encode())


_WORD_RE = re.compile(r"([A-Z])\s*([-+]?\d*\.?\d+)")


class GrblEmulator(_LineEmulator):
    """A Grbl 1.1 gantry: 128-byte RX buffer, ``ok``/``error:N`` per line, ``?`` out of band,
    welcome line on boot and on soft reset, Alarm after boot while homing is enabled.

    Args:
        homing_enabled: ``$22=1``: boots in Alarm until ``$H`` or ``$X``.
        home_time: s a homing cycle takes (``ok`` comes after it, no status reports meanwhile).
        line_time: s Grbl takes per line, so a host that does not wait for ``ok`` overruns the
            buffer (counted in :attr:`overruns`).
        reset_on_open: reboot (after ``boot_delay`` s) each time the host opens the port, as an
            Arduino does when DTR pulses (gnea/grbl #160): motion stops and the position is lost.
            False: a board whose reset is wired off; the host then needs a soft reset (0x18).
    """

    line_ending = b"\r\n"

    def __init__(self, travel: float = 0.05, speed: float = 0.05, homing_enabled: bool = True,
                 home_time: float = 0.05, line_time: float = 0.002, reset_on_open: bool = True,
                 boot_delay: float = 0.05, name: str = "ttyGRBL0") -> None:
        super().__init__(name, travel, speed)
        self.reset_on_open = reset_on_open
        self.boot_delay = boot_delay
        self.resets_on_open = 0
        self._boot_at: float | None = None
        self.homing_enabled = homing_enabled
        self.home_time = home_time
        self.line_time = line_time
        self.overruns = 0
        self.state = "Idle"
        self._absolute = True
        self._pending: list[str] = []
        self._busy_until = 0.0
        self._homing_until: float | None = None
        self._next_error: int | None = None
        self.boot()

    # -- faults -----------------------------------------------------------------------------
    def inject_error(self, code: int) -> None:
        """Answer the next line with ``error:code``."""
        self._next_error = code

    def trigger_alarm(self, code: int = 1) -> None:
        """An alarm now (1: hard limit): motion stops, ``ALARM:code``, state Alarm."""
        self.axes.stop(time.monotonic())
        self.state = "Alarm"
        self.axes.homed = False
        self._write(f"ALARM:{code}")

    def boot(self) -> None:
        """Power-up or reset: welcome line, Alarm if homing is enabled and position is unknown."""
        self._pending.clear()
        self._homing_until = None
        self.axes.homed = False
        self.state = "Alarm" if self.homing_enabled else "Idle"
        self._write("Grbl 1.1h ['$' for help]")
        if self.homing_enabled:
            self._write("[MSG:'$H'|'$X' to unlock]")

    def replug(self) -> None:
        super().replug()
        self.boot()

    # -- wire -------------------------------------------------------------------------------
    def _write(self, text: str) -> None:
        self.device.write(text.encode("ascii") + self.line_ending)

    def _on_bytes(self, data: bytes) -> None:
        if self._boot_at is not None:
            return  # rebooting: bytes are lost
        for byte in data:
            char = bytes([byte])
            if char == grbl.STATUS_QUERY:
                if self._homing_until is None:  # no reports during homing [S17]
                    self._write(grbl.format_status(self._state_name(), 1000.0 * self.axes.position(time.monotonic())))
            elif char == grbl.SOFT_RESET:
                if self.axes.is_busy(time.monotonic()):
                    self.trigger_alarm(3)
                self._rx.clear()
                self.boot()
            elif char in (b"!", b"~"):
                continue
            elif len(self._rx) >= grbl.RX_BUFFER_SIZE:
                self.overruns += 1  # the byte is lost, as on the real controller
            else:
                self._rx.append(byte)

    def _state_name(self) -> str:
        if self.state == "Alarm":
            return "Alarm"
        return "Run" if self.axes.is_busy(time.monotonic()) else "Idle"

    def _tick(self, now: float) -> None:
        if self.device.host_opened() and self.reset_on_open:
            self.axes.stop(now)
            self._rx.clear()
            self._boot_at = now + self.boot_delay  # the bootloader runs first, then the banner
            self.state = "Sleep"
        if self._boot_at is not None:
            if now < self._boot_at:
                self._rx.clear()  # nothing is read while the board reboots
                return
            self._boot_at = None
            self.resets_on_open += 1
            self.boot()
        if self._homing_until is not None and now >= self._homing_until:
            self._homing_until = None
            self.axes.homed = True
            self.state = "Idle"
            self._reply(b"ok\r\n")
        if self._homing_until is None and now >= self._busy_until:
            self._process_lines(max_lines=1)  # one line per line_time, as the controller parses them
            self._busy_until = now + self.line_time

    def _on_line(self, line: str, now: float) -> None:
        if self._next_error is not None:
            code, self._next_error = self._next_error, None
            self._reply(f"error:{code}\r\n".encode())
            return
        if line.startswith("$"):
            self._system(line, now)
            return
        if self.state == "Alarm":
            self._reply(b"error:9\r\n")
            return
        result = self._gcode(line.upper(), now)
        if result is not None:
            self._reply(result.encode() + self.line_ending)

    def _system(self, line: str, now: float) -> None:
        if line == "$H":
            if not self.homing_enabled:
                self._reply(b"error:5\r\n")
                return
            self.state = "Home"
            self.axes.move(np.zeros(3), now)
            self._homing_until = now + self.home_time
        elif line == "$X":
            self.state = "Idle"
            self._write("[MSG:Caution: Unlocked]")
            self._reply(b"ok\r\n")
        elif line == "$I":
            self._write("[VER:1.1h.20190825:]")
            self._write("[OPT:V,15,128]")
            self._reply(b"ok\r\n")
        else:
            self._reply(b"error:3\r\n")

    def _gcode(self, line: str, now: float) -> str | None:
        words = _WORD_RE.findall(line)
        if not words and line.strip():
            return "error:1"
        target = self.axes.position(now)
        moving = False
        for letter, value in words:
            number = float(value)
            if letter == "G" and number in (90.0, 91.0):
                self._absolute = number == 90.0
            elif letter == "G" and number in (0.0, 1.0):
                moving = True
            elif letter == "G" and number == 21.0:
                continue
            elif letter == "G" and number == 20.0:
                return "error:20"  # inches: not emulated
            elif letter in "XYZ":
                index = "XYZ".index(letter)
                metres = number / 1000.0
                target[index] = metres if self._absolute else target[index] + metres
                moving = True
            elif letter != "F":
                return "error:20"
        if moving:
            if not self.axes.in_travel(target):
                self.trigger_alarm(2)  # soft limit: the alarm replaces the line's ok
                return None
            self.axes.move(target, now)
        return "ok"
