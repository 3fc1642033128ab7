"""``GrblClient``: Grbl 1.1 in simple streaming mode, with every reply matched to its own line.

Grbl answers every line with ``ok`` or ``error:N``, in the order the lines were sent, but not
always in time (it answers late while it waits for room in its planner). So the client counts the
lines still unanswered. After a timeout (or a reply that no line was waiting for) the next command
first resynchronises: it sends ``$G`` and reads up to the ``ok`` after its ``[GC:...]`` line, which
ends every earlier answer. If even that fails, the client halts and soft-resets Grbl, whose welcome
line is a barrier nothing can cross. No reply is ever taken as the answer to the wrong line.

Alarms follow gnea/grbl ``doc/markdown/interface.md`` [S17] (see :mod:`.grbl`): after a hard or
soft limit Grbl takes nothing but a soft reset, so :meth:`GrblClient.home` resets, then homes
(:meth:`GrblClient.unlock` resets, then unlocks); a homing cycle that fails (ALARM:6-9) needs a
person and raises :class:`~.grbl.GrblHomingError`.
:meth:`GrblClient.stop` is a feed hold, then (once at rest, position kept) a soft reset that drops
the queued moves.
"""

from __future__ import annotations

import logging
import time

import numpy as np

from handsdk.drivers._serial import LinePort
from handsdk.drivers.xyz_stage import grbl
from handsdk.drivers.xyz_stage.config import XyzSerialStageConfig
from handsdk.interfaces.errors import DeviceNotFoundError, DeviceTimeoutError, ProtocolError
from handsdk.interfaces.samples import FloatArray

logger = logging.getLogger(__name__)


class GrblClient:
    """One Grbl controller on a :class:`LinePort`; positions in m."""

    def __init__(self, lines: LinePort, config: XyzSerialStageConfig, where: str) -> None:
        self.lines = lines
        self.config = config
        self.where = where
        self.alarm: grbl.GrblAlarmError | None = None
        self.resyncs = 0  # times replies had to be resynchronised (late, lost or extra replies)
        self._unanswered = 0  # lines sent whose ok/error has not come yet
        self._stray = False  # a reply came that no line was waiting for
        self._needs_reset = False  # a critical alarm: Grbl takes nothing but a soft reset
        self._homed = False
        self._work_offset_mm = np.zeros(3)  # WCO, from the reports that carry it
        self._move_target_mm: FloatArray | None = None
        self._move_accepted_at = 0.0

    # -- reading ----------------------------------------------------------------------------
    def _take(self, line: str) -> grbl.GrblError | str | None:
        """Book-keep one line from Grbl. Returns ``"ok"`` or a :class:`GrblError` for a response,
        ``"gc"`` for a ``[GC:`` line, ``"banner"``, ``"status"``, else None. Raises the alarm of an
        ``ALARM:N`` line."""
        if line == "ok" or line.startswith("error:"):
            try:
                error = grbl.error_for(line, self.where)
            except ProtocolError as err:
                logger.warning("%s: skipping %s", self.where, err)
                return None
            if self._unanswered == 0:
                self._stray = True
                logger.warning("%s: Grbl sent %r that no line was waiting for", self.where, line)
                return None
            self._unanswered -= 1
            return error if isinstance(error, grbl.GrblError) else "ok"
        if line.startswith("ALARM:"):
            try:
                alarm = grbl.error_for(line, self.where)
            except ProtocolError as err:
                logger.warning("%s: skipping %s", self.where, err)
                return None
            if isinstance(alarm, grbl.GrblAlarmError):
                self.alarm = alarm
                self._homed = False
                self._needs_reset |= alarm.code in grbl.CRITICAL_ALARMS
                raise alarm
            return None
        if line == grbl.RESET_TO_CONTINUE:
            self._needs_reset = True
            return None
        if grbl.is_banner(line):  # Grbl (re)started: its buffers are empty, nothing is owed
            self._unanswered, self._stray, self._needs_reset = 0, False, False
            self._homed = False  # unless a reset of ours at rest says otherwise (soft_reset)
            return "banner"
        if line.startswith("[GC:"):
            return "gc"
        if line.startswith("<"):
            return "status"
        logger.debug("%s: Grbl says %r", self.where, line)
        return None

    def _drain(self) -> None:
        """Book-keep whatever Grbl already sent (a late or duplicated reply) without waiting; an
        alarm among it is raised."""
        while (line := self.lines.read_line(0.0)) is not None:
            self._take(line)

    def _catch_up(self) -> None:
        """:meth:`_drain`, keeping alarms as state (:attr:`alarm`) instead of raising them."""
        while True:
            try:
                self._drain()
                return
            except grbl.GrblAlarmError:
                continue

    # -- lines ------------------------------------------------------------------------------
    def send_line(self, text: str, timeout: float | None = None) -> None:
        """Send one line and wait for its own ``ok``.

        Raises:
            GrblError: Grbl answered this line ``error:N``.
            GrblAlarmError: an alarm came instead (a soft limit replaces the line's ``ok``).
            DeviceTimeoutError: no answer in time; the next command resynchronises first.
        """
        if len(text) + 1 > grbl.RX_BUFFER_SIZE:
            raise ProtocolError(f"Grbl line longer than its {grbl.RX_BUFFER_SIZE}-byte buffer: {text!r}")
        self._require_unlocked()
        self._drain()
        if self._unanswered or self._stray:
            self._resync()
        wait = timeout or self.config.reply_timeout
        self.lines.write_line(text)
        self._unanswered += 1
        deadline = time.monotonic() + wait
        while (remaining := deadline - time.monotonic()) > 0:
            line = self.lines.read_line(remaining)
            if line is None:
                break
            kind = self._take(line)
            if kind == "banner":
                raise grbl.GrblAlarmError(f"{self.where}: Grbl reset while {text!r} waited for its "
                                          f"answer; the line was lost and so is the position: "
                                          f"home() again", 0)
            if self._unanswered == 0 and (kind == "ok" or isinstance(kind, grbl.GrblError)):
                if isinstance(kind, grbl.GrblError):
                    raise kind
                return
            if kind == "ok" or isinstance(kind, grbl.GrblError):
                logger.warning("%s: late answer %r to an earlier line", self.where, line)
        raise DeviceTimeoutError(f"{self.where}: Grbl did not answer {text!r} within {wait} s "
                                 f"(lost or late reply); the next command resynchronises first")

    def _resync(self) -> None:
        """Match up replies again: ``$G``, then read to the ``ok`` after its ``[GC:`` line."""
        self.resyncs += 1
        logger.warning("%s: resynchronising with Grbl (%d line(s) unanswered%s)", self.where,
                       self._unanswered, ", an unexpected reply" if self._stray else "")
        self.lines.write_line(grbl.PARSER_STATE)
        self._unanswered += 1
        self._stray = False  # it has done its job: the reply it was is drained
        seen_state = False
        deadline = time.monotonic() + self.config.reply_timeout * (self._unanswered + 1)
        while (remaining := deadline - time.monotonic()) > 0:
            line = self.lines.read_line(remaining)
            if line is None:
                break
            kind = self._take(line)
            if kind == "banner":
                return
            answered = kind == "ok" or isinstance(kind, grbl.GrblError)
            # the ok after [GC: ends every earlier answer; without $G support (error:3, no [GC:)
            # the count alone says every line, $G included, got its one answer
            if answered and (seen_state or self._unanswered == 0):
                self._unanswered = 0
                return
            seen_state |= kind == "gc"
        logger.error("%s: Grbl did not answer in order; halting and resetting it", self.where)
        self._halt()
        raise DeviceTimeoutError(f"{self.where}: Grbl's replies could not be matched to lines, so "
                                 f"it was halted and reset (queued moves dropped); repeat the command")

    def _require_unlocked(self) -> None:
        if self._needs_reset:
            code = self.alarm.code if self.alarm is not None else 0
            raise grbl.GrblAlarmError(f"{self.where}: Grbl is locked after a limit alarm "
                                      f"({code}) and takes nothing but a soft reset; home() resets "
                                      f"and homes it", code)

    # -- reset and hold ---------------------------------------------------------------------
    def _wait_banner(self, timeout: float) -> str | None:
        deadline = time.monotonic() + timeout
        while (remaining := deadline - time.monotonic()) > 0:
            line = self.lines.read_line(remaining)
            if line is None:
                return None
            try:
                if self._take(line) == "banner":
                    return line
            except grbl.GrblAlarmError:
                continue  # ALARM:3 from a reset in motion; the state report says the rest
        return None

    def soft_reset(self, keeps_position: bool) -> None:
        """0x18 and wait for the welcome line; Grbl's buffers and queued moves are gone.

        Args:
            keeps_position: Grbl was at rest (idle, ``Hold:0`` or locked), so homing still holds.
        """
        homed = self._homed and keeps_position
        was_locked = self.alarm is not None or self._needs_reset
        self.lines.write_bytes(grbl.SOFT_RESET)
        if self._wait_banner(self.config.grbl_boot_timeout) is None:
            raise DeviceTimeoutError(f"{self.where}: no Grbl welcome line within "
                                     f"{self.config.grbl_boot_timeout} s of a soft reset")
        self._homed = homed
        self.alarm = None
        self._report()  # learns whether Grbl came back in Alarm
        if self.alarm is not None and self.alarm.code == 0 and keeps_position and not was_locked:
            self.send_line("$X")  # a controller that locks on every reset: the position was kept
            self.alarm = None
        if self.alarm is None:
            self.send_line("G21 G90")  # a reset restores the parser's defaults

    def _halt(self) -> None:
        """Feed hold until at rest, then a soft reset: the queued moves are dropped."""
        if self._needs_reset:  # a limit alarm already stopped the motion
            self.soft_reset(keeps_position=True)
            return
        self.lines.write_bytes(grbl.FEED_HOLD)
        deadline = time.monotonic() + self.config.grbl_hold_timeout
        at_rest = False
        while time.monotonic() < deadline:
            try:
                report = self._report()
            except DeviceTimeoutError:
                continue
            except grbl.GrblAlarmError:  # an alarm stopped it first; only a reset is left to do
                break
            if report.state in ("Idle", "Alarm") and self._unanswered == 0 and not self._stray:
                return  # nothing moving, nothing queued
            if report.state in ("Idle", "Alarm") or (report.state == "Hold" and report.substate != 1):
                at_rest = True
                break
        self.soft_reset(keeps_position=at_rest)

    # -- StageClient ------------------------------------------------------------------------
    def connect(self) -> None:
        banner = self._wait_banner(self.config.grbl_boot_timeout)
        if banner is None:  # DTR held off (no reset) or the reset came before we read: reset now
            self.lines.write_bytes(grbl.SOFT_RESET)
            banner = self._wait_banner(self.config.grbl_boot_timeout)
        if banner is None:
            raise DeviceNotFoundError(f"{self.where}: no Grbl welcome line on {self.config.port} "
                                      f"within {self.config.grbl_boot_timeout} s; is it a Grbl "
                                      f"controller at {self.config.baudrate} baud?")
        self._homed = False
        self._report()  # learns whether Grbl booted in Alarm (homing enabled: it does)
        if self.alarm is not None and self.config.grbl_unlock:
            self.unlock()
        elif self.alarm is None:
            self.send_line("G21 G90")  # mm, absolute; refused (error:9) while in Alarm

    def home(self) -> None:
        """Home; after a limit alarm, soft-reset first (Grbl takes nothing else then)."""
        self._catch_up()
        if not self._needs_reset:
            try:
                report = self._report()
            except DeviceTimeoutError:  # no status report: treated as locked
                self._needs_reset = True
            except grbl.GrblAlarmError:  # an alarm just came; kept in self.alarm / _needs_reset
                pass
            else:
                if report.state not in ("Idle", "Alarm"):
                    self._halt()
        if self._needs_reset:
            self.soft_reset(keeps_position=False)
        try:
            self.send_line("$H", timeout=self.config.home_timeout)  # ok comes when the cycle is done
        except grbl.GrblAlarmError as err:
            if err.code in grbl.HOMING_ALARMS:
                raise grbl.GrblHomingError(f"{err}. Homing failed after the driver's own reset: a "
                                           f"person must check the limit switches, their wiring "
                                           f"and that the travel is clear, then home again",
                                           err.code) from err
            raise
        self.alarm = None
        self._homed = True
        self.send_line("G21 G90")

    def unlock(self) -> None:
        """Leave Alarm without homing (``$X``), soft-resetting first after a limit alarm; the
        position is then not known (not homed). Only where the position is known some other way."""
        self._catch_up()
        if self._needs_reset:
            self.soft_reset(keeps_position=False)
        self.send_line("$X")
        self.alarm = None
        self.send_line("G21 G90")

    def move_to(self, position: FloatArray) -> None:
        self._require_unlocked()
        if self.alarm is not None:
            raise grbl.GrblAlarmError(f"{self.alarm}; moves are locked out until then", self.alarm.code)
        target_mm = 1000.0 * position
        x, y, z = target_mm.tolist()
        feed = self.config.max_speed * 60000.0  # mm/min
        self.send_line(f"G90 G1 X{x:.4f} Y{y:.4f} Z{z:.4f} F{feed:.1f}")
        self._move_target_mm, self._move_accepted_at = target_mm, time.monotonic()

    def stop(self) -> None:
        self._catch_up()
        self._halt()
        self._move_target_mm = None

    def _report(self) -> grbl.GrblStatus:
        """One status report (``?``); malformed reports are skipped until the deadline."""
        self._require_unlocked()
        self.lines.write_bytes(grbl.STATUS_QUERY)
        deadline = time.monotonic() + self.config.reply_timeout
        while (remaining := deadline - time.monotonic()) > 0:
            line = self.lines.read_line(remaining)
            if line is None:
                break
            if self._take(line) != "status":
                continue
            try:
                report = grbl.parse_status(line)
            except ProtocolError as err:
                logger.warning("%s: skipping %s", self.where, err)
                continue
            if report.state == "Alarm" and self.alarm is None:
                self.alarm = grbl.GrblAlarmError(f"{self.where}: Grbl is in Alarm; home() homes it", 0)
            return report
        raise DeviceTimeoutError(f"{self.where}: no Grbl status report within "
                                 f"{self.config.reply_timeout} s (lost reply)")

    def status(self) -> tuple[FloatArray, bool, bool]:
        """Position in the work frame (MPos - WCO), the frame the G90 moves are written in."""
        report = self._report()
        if report.work_offset is not None:
            self._work_offset_mm = report.work_offset
        work_mm = report.machine_position - self._work_offset_mm
        idle = report.is_idle or report.state == "Alarm"
        target = self._move_target_mm
        if idle and target is not None:
            if np.allclose(work_mm, target, atol=2e-3):
                self._move_target_mm = None
            elif time.monotonic() - self._move_accepted_at < self.config.reply_timeout:
                idle = False  # a move's ok comes before its motion starts: not done yet
        return work_mm / 1000.0, idle, self._homed
