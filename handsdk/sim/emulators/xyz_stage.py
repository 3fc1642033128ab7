"""Emulators of a Zaber ASCII stage and a GRBL gantry on pseudo-terminals.

Both share a three-axis motion model (travel time at a set speed, travel limits, homing) and speak
their protocol through the tables in :mod:`handsdk.drivers.xyz_stage.zaber` and
:mod:`handsdk.drivers.xyz_stage.grbl`, so driver and emulator use one description of the wire.
Facts and their sources are in those modules and in reference/stage_twendy.md A.2-A.3, A.6.

Faults on demand, on both: lost, late and duplicated replies (late ones stay in order, as a busy
controller's do), hostile bytes, unplug/replug. Zaber: rejected commands (``RJ``), moves rejected
on one axis, fault flags. GRBL: ``error:N``, alarms (a hard or soft limit locks Grbl until a soft
reset), failed homing, a replugged board that reboots (welcome line, Alarm, position lost).

>>> emulator = GrblEmulator(); emulator.start()
>>> emulator.path.endswith("ttyGRBL0")
True
>>> emulator.close()
"""

from __future__ import annotations

import collections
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

    @property
    def target(self) -> FloatArray:
        return self._target.copy()

    def position(self, now: float) -> FloatArray:
        span = self._t1 - self._t0
        fraction = np.where(span > 0, np.clip((now - self._t0) / np.where(span > 0, span, 1.0), 0.0, 1.0), 1.0)
        return self._start + fraction * (self._target - self._start)

    def is_busy(self, now: float, axis: int | None = None) -> bool:
        ends = self._t1 if axis is None else self._t1[axis : axis + 1]
        return bool(np.any(now < ends))

    def in_travel(self, target: FloatArray) -> bool:
        return bool(np.all(target >= -1e-12) and np.all(target <= self.travel + 1e-12))

    def move(self, target: FloatArray, now: float, duration: float | None = None) -> None:
        """A coordinated move of all axes (at ``speed``, or over ``duration`` s)."""
        start = self.position(now)
        if duration is None:
            duration = float(np.max(np.abs(target - start))) / self.speed
        self._start, self._target = start, np.array(target, dtype=np.float64)
        self._t0[:], self._t1[:] = now, now + duration

    def move_axis(self, axis: int, value: float, now: float) -> None:
        """Move one axis; the others go on with their own moves."""
        start = self.position(now)
        self._start[axis], self._target[axis] = start[axis], value
        self._t0[axis], self._t1[axis] = now, now + abs(value - start[axis]) / self.speed

    def stop(self, now: float, axis: int | None = None) -> None:
        """Stop every axis, or only ``axis``, where it is now."""
        here = self.position(now)
        axes = range(3) if axis is None else (axis,)
        for index in axes:
            self._start[index] = self._target[index] = here[index]
            self._t0[index] = self._t1[index] = now


class _LineEmulator:
    """A pty, a thread that reads host lines and answers them, and the shared motion model.

    Replies go through an outbox so they can be delayed, duplicated or lost while staying in order;
    unsolicited lines (alerts, status reports, alarms) go out at once.
    """

    line_ending = b"\r\n"

    def __init__(self, name: str, travel: float, speed: float) -> None:
        self.device = PtyDevice(name)
        self.axes = AxesModel(travel, speed)
        self.lines_received = 0
        self._drop_replies = 0
        self._duplicate_replies = 0
        self._duplicate_after = 0.0
        self._reply_delays: collections.deque[float] = collections.deque()
        self._outbox: collections.deque[tuple[float, bytes]] = collections.deque()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._rx = bytearray()

    @property
    def path(self) -> str:
        return self.device.path

    # -- faults -----------------------------------------------------------------------------
    def drop_replies(self, n: int = 1) -> None:
        """Swallow the next ``n`` replies (lost replies)."""
        with self._lock:
            self._drop_replies += n

    def delay_replies(self, seconds: float, n: int = 1) -> None:
        """Send the next ``n`` replies ``seconds`` late; later replies wait behind them."""
        with self._lock:
            self._reply_delays.extend([seconds] * n)

    def duplicate_replies(self, n: int = 1, after: float = 0.0) -> None:
        """Send each of the next ``n`` replies twice, the copy ``after`` s after the original."""
        with self._lock:
            self._duplicate_replies += n
            self._duplicate_after = after

    def send_garbage(self, text: str = "\x07#$%garbage") -> None:
        """An unsolicited line of ``text`` (latin-1), as line noise or a confused device sends."""
        self.device.write(text.encode("latin-1") + self.line_ending)

    def send_raw(self, data: bytes) -> None:
        """Any bytes at all, unframed (hostile input)."""
        self.device.write(data)

    def unplug(self) -> None:
        self.device.unplug()

    def replug(self) -> None:
        self.device.replug()

    # -- thread -----------------------------------------------------------------------------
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

    @property
    def replies_held(self) -> bool:
        """A reply is waiting in the outbox (a late one)."""
        return bool(self._outbox)

    def _reply(self, data: bytes) -> None:
        now = time.monotonic()
        with self._lock:
            if self._drop_replies:
                self._drop_replies -= 1
                return
            release = now + (self._reply_delays.popleft() if self._reply_delays else 0.0)
            if self._outbox:
                release = max(release, self._outbox[-1][0])
            self._outbox.append((release, data))
            if self._duplicate_replies:
                self._duplicate_replies -= 1
                self._outbox.append((release + self._duplicate_after, data))
        self._flush_outbox(now)

    def _flush_outbox(self, now: float) -> None:
        while True:
            with self._lock:
                if not self._outbox or self._outbox[0][0] > now:
                    return
                _, data = self._outbox.popleft()
            self.device.write(data)

    def _clear_outbox(self) -> None:
        with self._lock:
            self._outbox.clear()

    def _run(self) -> None:
        while not self._stop.is_set():
            data = self.device.read(0.005 if self._outbox else 0.01)
            self._on_bytes(data)
            now = time.monotonic()
            self._flush_outbox(now)
            self._tick(now)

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

    Positions in microsteps of ``microstep`` m (one size, or one per axis); ``WR`` (no reference
    position) until homed; ``get limit.min`` / ``get limit.max`` give the travel in microsteps; an
    ``!`` alert when a move ends if ``alerts`` is on.
    """

    def __init__(self, travel: float = 0.05, speed: float = 0.05,
                 microstep: float | tuple[float, float, float] = 0.49609375e-6,
                 one_controller: bool = False, alerts: bool = False, name: str = "ttyZABER0") -> None:
        super().__init__(name, travel, speed)
        self.microsteps = np.broadcast_to(np.asarray(microstep, dtype=np.float64), (3,)).copy()
        self.alerts = alerts
        self.addresses = [(1, 1), (1, 2), (1, 3)] if one_controller else [(1, 1), (2, 1), (3, 1)]
        self.warnings = ["--"] * 3  # injected per-axis flags (faults)
        self.homed = [False] * 3
        self.stops_received = [0] * 3
        self._reject_next = 0
        self._rejected_axes: dict[int, str] = {}
        self._was_busy = [False] * 3

    @property
    def microstep(self) -> float:
        """The x axis's microstep size, m (all axes', when they share one)."""
        return float(self.microsteps[0])

    # -- faults -----------------------------------------------------------------------------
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

    def reject_moves(self, axis_index: int, reason: str | None = "BADDATA") -> None:
        """Reject every move on axis 0..2 with ``reason`` (None: accept them again)."""
        if reason is None:
            self._rejected_axes.pop(axis_index, None)
        else:
            self._rejected_axes[axis_index] = reason

    # -- protocol ---------------------------------------------------------------------------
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
            return True, str(round(self.axes.position(now)[index] / self.microsteps[index]))
        if words[:2] in (["get", "limit.min"], ["get", "limit.max"]):
            travel = 0.0 if words[1] == "limit.min" else self.axes.travel
            return True, str(int(travel / self.microsteps[index]))
        if words[:1] == ["home"]:
            self.axes.move_axis(index, 0.0, now)
            self.homed[index] = True
        elif words[:2] in (["move", "abs"], ["move", "rel"]) and len(words) == 3:
            return self._move(index, words[1], words[2], now)
        elif words[:1] == ["stop"]:
            self.stops_received[index] += 1
            self.axes.stop(now, index)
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
        if words[:1] != ["get"] and ok:
            data = results[0][1]
        busy = any(self.axes.is_busy(now, index) for index in indices)
        for index in indices:
            self._was_busy[index] = self.axes.is_busy(now, index)
        flag = next((f for f in (self._flag(i) for i in indices) if f != "--"), "--")
        reply = zaber.ZaberReply("reply", device, axis, command.message_id, ok, busy, flag, data)
        self._reply(reply.encode(checksum))

    def _move(self, index: int, mode: str, value: str, now: float) -> tuple[bool, str]:
        try:
            steps = int(value) if len(value) <= 19 else None  # a device's values are 64-bit at most
        except ValueError:
            steps = None
        if steps is None:
            return False, "BADDATA"
        if index in self._rejected_axes:
            return False, self._rejected_axes[index]
        target = self.axes.position(now)
        if mode == "abs":
            target[index] = steps * self.microsteps[index]
        else:
            target[index] += steps * self.microsteps[index]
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
CRITICAL_ALARMS = (1, 2)  # hard and soft limit: "[MSG:Reset to continue]", locked until a reset [S17]


class GrblEmulator(_LineEmulator):
    """A Grbl 1.1 gantry: 128-byte RX buffer, ``ok``/``error:N`` per line, ``?`` out of band,
    welcome line on boot and on soft reset, Alarm after boot while homing is enabled.

    Behaviour from gnea/grbl ``doc/markdown/interface.md`` [S17]:

    * a hard or soft limit (ALARM:1, ALARM:2) is a critical event: ``[MSG:Reset to continue]``
      follows the alarm, and until a soft reset Grbl takes no line and answers no ``?``; after
      the reset it is in Alarm (``[MSG:'$H'|'$X' to unlock]``) until ``$H`` or ``$X``;
    * ``!`` feed hold decelerates (``Hold:1``) to a stop (``Hold:0``); ``~`` resumes; a reset in
      ``Hold:0`` or at rest keeps the position and the state, a reset while moving or in
      ``Hold:1`` throws ALARM:3 (position lost), during homing ALARM:6;
    * a failed homing cycle throws its alarm (6-9) and Grbl re-initialises in Alarm.

    Args:
        homing_enabled: ``$22=1``: boots in Alarm until ``$H`` or ``$X``.
        home_time: s a homing cycle takes (``ok`` comes after it, no status reports meanwhile).
        line_time: s Grbl takes per line, so a host that does not wait for ``ok`` overruns the
            buffer (counted in :attr:`overruns`).
        hold_time: s a feed hold takes to decelerate to a stop.
        reset_on_open: reboot (after ``boot_delay`` s) each time the host opens the port, as an
            Arduino does when DTR pulses (gnea/grbl #160): motion stops and the position is lost.
            False: a board whose reset is wired off; the host then needs a soft reset (0x18).
    """

    line_ending = b"\r\n"

    def __init__(self, travel: float = 0.05, speed: float = 0.05, homing_enabled: bool = True,
                 home_time: float = 0.05, line_time: float = 0.002, reset_on_open: bool = True,
                 boot_delay: float = 0.05, hold_time: float = 0.02, name: str = "ttyGRBL0") -> None:
        super().__init__(name, travel, speed)
        self.reset_on_open = reset_on_open
        self.boot_delay = boot_delay
        self.resets_on_open = 0
        self.soft_resets = 0
        self.feed_holds = 0
        self._boot_at: float | None = None
        self.homing_enabled = homing_enabled
        self.home_time = home_time
        self.line_time = line_time
        self.hold_time = hold_time
        self.overruns = 0
        self.state = "Idle"
        self.locked = False  # a critical alarm: nothing but a soft reset is taken
        self._hold_until: float | None = None
        self._resume_target: FloatArray | None = None
        self._absolute = True
        self._busy_until = 0.0
        self._homing_until: float | None = None
        self._homing_failure: int | None = None
        self._next_error: tuple[int, str | None] | None = None
        self.boot()

    # -- faults -----------------------------------------------------------------------------
    def inject_error(self, code: int, match: str | None = None) -> None:
        """Answer the next line (the next one containing ``match``, when given) with ``error:code``."""
        self._next_error = (code, match)

    def trigger_alarm(self, code: int = 1) -> None:
        """An alarm now (1: hard limit): motion stops, ``ALARM:code``, state Alarm; a hard or soft
        limit also locks Grbl until a soft reset."""
        self.axes.stop(time.monotonic())
        self._hold_until = self._resume_target = None
        self.state = "Alarm"
        self.axes.homed = False
        self._write(f"ALARM:{code}")
        if code in CRITICAL_ALARMS:
            self.locked = True
            self._write("[MSG:Reset to continue]")

    def fail_next_homing(self, code: int = 9) -> None:
        """The next ``$H`` ends in ``ALARM:code`` (9: limit switch not found, 8: pull-off failed)."""
        self._homing_failure = code

    def boot(self) -> None:
        """Power-up: welcome line, Alarm if homing is enabled (the position is unknown)."""
        self.axes.homed = False
        self._initialise("Alarm" if self.homing_enabled else "Idle")

    def _initialise(self, state: str) -> None:
        """What Grbl does after power-up or reset: buffers flushed, welcome line, ``state``."""
        self._rx.clear()
        self._clear_outbox()
        self._homing_until = self._hold_until = self._resume_target = None
        self.locked = False
        self.state = state
        self._write("Grbl 1.1h ['$' for help]")
        if state == "Alarm":
            self._write("[MSG:'$H'|'$X' to unlock]")

    def soft_reset(self, now: float) -> None:
        """0x18: stop; a reset in motion loses the position (ALARM:3, or 6 while homing)."""
        self.soft_resets += 1
        state = self.state
        if self._homing_until is not None:
            self.trigger_alarm(6)
            state = "Alarm"
        elif self.axes.is_busy(now):  # moving, or a feed hold still decelerating
            self.trigger_alarm(3)
            state = "Alarm"
        self.axes.stop(now)
        self._initialise("Alarm" if state == "Alarm" else "Idle")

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
            now = time.monotonic()
            if char == grbl.SOFT_RESET:
                self.soft_reset(now)
            elif self.locked:
                if char != grbl.STATUS_QUERY and len(self._rx) < grbl.RX_BUFFER_SIZE:
                    self._rx.append(byte)  # waits, unread, until the reset flushes it
            elif char == grbl.STATUS_QUERY:
                if self._homing_until is None:  # no reports during homing [S17]
                    self._write(grbl.format_status(self._state_name(now), 1000.0 * self.axes.position(now)))
            elif char == grbl.FEED_HOLD:
                self._feed_hold(now)
            elif char == grbl.CYCLE_START:
                self._resume(now)
            elif len(self._rx) >= grbl.RX_BUFFER_SIZE:
                self.overruns += 1  # the byte is lost, as on the real controller
            else:
                self._rx.append(byte)

    def _feed_hold(self, now: float) -> None:
        self.feed_holds += 1
        if self.state == "Alarm" or self._hold_until is not None or not self.axes.is_busy(now):
            return
        self._resume_target = self.axes.target
        start, goal = self.axes.position(now), self.axes.target
        remaining = float(np.max(np.abs(goal - start)))
        travel = min(remaining, 0.5 * self.axes.speed * self.hold_time)  # decelerating to rest
        direction = (goal - start) / remaining if remaining > 0 else np.zeros(3)
        self.axes.move(start + travel * direction, now, duration=self.hold_time)
        self._hold_until = now + self.hold_time

    def _resume(self, now: float) -> None:
        if self._hold_until is not None and now >= self._hold_until and self._resume_target is not None:
            self.axes.move(self._resume_target, now)
            self._hold_until = self._resume_target = None

    def _state_name(self, now: float) -> str:
        if self.state == "Alarm":
            return "Alarm"
        if self._hold_until is not None:
            return "Hold:1" if now < self._hold_until else "Hold:0"
        return "Run" if self.axes.is_busy(now) else "Idle"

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
            self._finish_homing()
        if self.locked or self._hold_until is not None or self.replies_held:
            return  # locked, holding, or busy with a line whose reply is late: no line is read
        if self._homing_until is None and now >= self._busy_until:
            self._process_lines(max_lines=1)  # one line per line_time, as the controller parses them
            self._busy_until = now + self.line_time

    def _finish_homing(self) -> None:
        self._homing_until = None
        if self._homing_failure is not None:
            code, self._homing_failure = self._homing_failure, None
            self.trigger_alarm(code)
            self._initialise("Alarm")
            return
        self.axes.homed = True
        self.state = "Idle"
        self._reply(b"ok\r\n")

    def _on_line(self, line: str, now: float) -> None:
        if self._next_error is not None and (self._next_error[1] or "") in line:
            code, self._next_error = self._next_error[0], None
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
        elif line == "$G":
            mode = "G90" if self._absolute else "G91"
            self._write(f"[GC:G0 G54 G17 G21 {mode} G94 M5 M9 T0 F0 S0]")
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
