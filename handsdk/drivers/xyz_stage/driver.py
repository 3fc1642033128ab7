"""``XyzSerialStage``: a three-axis stage on a serial port, Zaber ASCII or GRBL by configuration.

The :class:`~handsdk.interfaces.stage.Stage` base enforces soft limits and resolution before a
protocol client sees a move; a client turns metres into its device's units and each protocol's
errors into typed ones (Zaber ``RJ`` -> :class:`ZaberRejectedError`, fault flags ->
``DeviceFaultError``; Grbl ``error:N`` -> :class:`GrblError`, ``ALARM`` -> :class:`GrblAlarmError`; a
reply that never comes -> ``DeviceTimeoutError``).

>>> from handsdk.sim.emulators.xyz_stage import ZaberEmulator
>>> emulator = ZaberEmulator(); emulator.start()
>>> with XyzSerialStage("stage", XyzSerialStageConfig(protocol="zaber", port=emulator.path)) as stage:
...     _ = stage.activate(); stage.home()
...     stage.move_to([0.001, 0.002, 0.003]).tolist()
[0.001, 0.002, 0.003]
>>> emulator.close()
"""

from __future__ import annotations

import logging
import time
from typing import Any, ClassVar, Protocol

import numpy as np

from handsdk.drivers._serial import LinePort, ReconnectingPort
from handsdk.drivers.xyz_stage import grbl, zaber
from handsdk.drivers.xyz_stage.config import XyzSerialStageConfig
from handsdk.interfaces.device import Clock
from handsdk.interfaces.errors import DeviceNotFoundError, DeviceTimeoutError, ProtocolError
from handsdk.interfaces.samples import FloatArray, StageState
from handsdk.interfaces.specs import StageSpec, frozen_array
from handsdk.interfaces.stage import Stage

logger = logging.getLogger(__name__)


class StageClient(Protocol):
    """What a protocol client does; positions in m."""

    def connect(self) -> None: ...

    def home(self) -> None: ...

    def move_to(self, position: FloatArray) -> None: ...

    def status(self) -> tuple[FloatArray, bool, bool]:
        """(position (3,) m, is_idle, is_homed)."""
        ...


class ZaberClient:
    """Zaber ASCII, one command per axis; replies matched by message id."""

    def __init__(self, lines: LinePort, config: XyzSerialStageConfig, where: str) -> None:
        self.lines = lines
        self.config = config
        self.where = where
        self._next_id = 0

    def request(self, device: int, axis: int, text: str) -> zaber.ZaberReply:
        """Send one command and return its reply; alerts and info lines are skipped."""
        self._next_id = (self._next_id + 1) % 100
        command = zaber.ZaberCommand(device, axis, text, self._next_id)
        self.lines.write_bytes(command.encode(self.config.zaber_checksums))
        deadline = time.monotonic() + self.config.reply_timeout
        while (remaining := deadline - time.monotonic()) > 0:
            line = self.lines.read_line(remaining)
            if line is None:
                break
            try:
                reply = zaber.parse_reply(line)
            except ProtocolError as err:
                logger.warning("%s: skipping %s", self.where, err)
                continue
            if reply.kind == "reply" and reply.message_id == command.message_id:
                reply.raise_for_fault(self.where)
                return reply
        raise DeviceTimeoutError(f"{self.where}: no reply from Zaber device {device} axis {axis} to "
                                 f"{text!r} within {self.config.reply_timeout} s (cable, baud rate, "
                                 f"device address?)")

    def connect(self) -> None:
        for device, axis in self.config.zaber_axes:
            self.request(device, axis, "get pos")

    def home(self) -> None:
        for device, axis in self.config.zaber_axes:
            self.request(device, axis, "home")

    def move_to(self, position: FloatArray) -> None:
        steps = np.rint(position / self.config.zaber_microstep).astype(np.int64)
        for (device, axis), target in zip(self.config.zaber_axes, steps.tolist()):
            self.request(device, axis, f"move abs {target}")

    def status(self) -> tuple[FloatArray, bool, bool]:
        position = np.zeros(3)
        idle = homed = True
        for index, (device, axis) in enumerate(self.config.zaber_axes):
            reply = self.request(device, axis, "get pos")
            position[index] = reply.value * self.config.zaber_microstep
            idle &= not reply.is_busy
            homed &= reply.warning not in zaber.NOT_HOMED_FLAGS
        return position, idle, homed


class GrblClient:
    """Grbl in simple streaming mode: one line, then wait for its ``ok``."""

    def __init__(self, lines: LinePort, config: XyzSerialStageConfig, where: str) -> None:
        self.lines = lines
        self.config = config
        self.where = where
        self._homed = False
        self.alarm: grbl.GrblAlarmError | None = None

    def _handle_unsolicited(self, line: str) -> None:
        error = grbl.error_for(line, self.where)
        if isinstance(error, grbl.GrblAlarmError):
            self.alarm = error
            self._homed = False
            logger.warning("%s", error)
        elif grbl.is_banner(line):
            logger.warning("%s: Grbl reset (%s); position lost, home again", self.where, line)
            self._homed = False

    def send_line(self, text: str, timeout: float | None = None) -> None:
        """Send one line and wait for ``ok``; ``error:N`` raises :class:`GrblError`."""
        if len(text) + 1 > grbl.RX_BUFFER_SIZE:
            raise ValueError(f"Grbl line longer than its {grbl.RX_BUFFER_SIZE}-byte buffer: {text!r}")
        self.lines.write_line(text)
        deadline = time.monotonic() + (timeout or self.config.reply_timeout)
        while (remaining := deadline - time.monotonic()) > 0:
            line = self.lines.read_line(remaining)
            if line is None:
                break
            if line == "ok":
                return
            error = grbl.error_for(line, self.where)
            if error is not None:  # error:N answers this line; ALARM:N (soft limit) replaces its ok
                self._handle_unsolicited(line)
                raise error
            self._handle_unsolicited(line)
        raise DeviceTimeoutError(f"{self.where}: Grbl did not answer {text!r} within "
                                 f"{timeout or self.config.reply_timeout} s (lost reply)")

    def connect(self) -> None:
        banner = self._wait_banner(self.config.grbl_boot_timeout)
        if banner is None:  # DTR held off (no reset) or the reset came before we read: reset now
            self.lines.write_bytes(grbl.SOFT_RESET)
            banner = self._wait_banner(self.config.grbl_boot_timeout)
        if banner is None:
            raise DeviceNotFoundError(f"{self.where}: no Grbl welcome line on {self.config.port} "
                                      f"within {self.config.grbl_boot_timeout} s; is it a Grbl "
                                      f"controller at {self.config.baudrate} baud?")
        self.status()  # learns whether Grbl booted in Alarm (homing enabled: it does)
        if self.alarm is not None and self.config.grbl_unlock:
            self.send_line("$X")
            self.alarm = None
        if self.alarm is None:
            self.send_line("G21 G90")  # mm, absolute; refused (error:9) while in Alarm

    def _wait_banner(self, timeout: float) -> str | None:
        deadline = time.monotonic() + timeout
        while (remaining := deadline - time.monotonic()) > 0:
            line = self.lines.read_line(remaining)
            if line is None:
                return None
            if grbl.is_banner(line):
                self._homed = False
                return line
        return None

    def home(self) -> None:
        self.send_line("$H", timeout=self.config.home_timeout)  # ok comes when the cycle is done
        self.alarm = None
        self._homed = True
        self.send_line("G21 G90")

    def move_to(self, position: FloatArray) -> None:
        if self.alarm is not None:
            raise self.alarm
        x, y, z = (1000.0 * position).tolist()
        feed = self.config.max_speed * 60000.0  # mm/min
        self.send_line(f"G90 G1 X{x:.4f} Y{y:.4f} Z{z:.4f} F{feed:.1f}")

    def status(self) -> tuple[FloatArray, bool, bool]:
        self.lines.write_bytes(grbl.STATUS_QUERY)
        deadline = time.monotonic() + self.config.reply_timeout
        while (remaining := deadline - time.monotonic()) > 0:
            line = self.lines.read_line(remaining)
            if line is None:
                break
            if line.startswith("<"):
                report = grbl.parse_status(line)
                if report.state == "Alarm" and self.alarm is None:
                    self.alarm = grbl.GrblAlarmError(f"{self.where}: Grbl is in Alarm; home ($H) "
                                                     f"or unlock ($X)", 0)
                return report.machine_position / 1000.0, report.is_idle, self._homed
            self._handle_unsolicited(line)
        raise DeviceTimeoutError(f"{self.where}: no Grbl status report within "
                                 f"{self.config.reply_timeout} s (lost reply)")


class XyzSerialStage(Stage):
    """A serial XYZ stage, Zaber ASCII or GRBL (``config.protocol``)."""

    backend: ClassVar[str] = "xyz_stage"
    Config = XyzSerialStageConfig

    def __init__(self, name: str, config: XyzSerialStageConfig, clock: Clock | None = None) -> None:
        spec = StageSpec(frozen_array(config.lower), frozen_array(config.upper), config.resolution,
                         config.max_speed)
        super().__init__(name, spec, clock)
        self.config = config
        port = ReconnectingPort(config.port, config.baudrate, timeout=0.02,
                                dsrdtr_off=config.protocol == "grbl")
        self._lines = LinePort(port)
        client_class = ZaberClient if config.protocol == "zaber" else GrblClient
        self._client: ZaberClient | GrblClient = client_class(self._lines, config, self.label)

    @classmethod
    def from_config(cls, name: str, config: XyzSerialStageConfig, resources: Any) -> XyzSerialStage:
        return cls(name, config, resources.clock)

    @property
    def client(self) -> ZaberClient | GrblClient:
        """The protocol client (for protocol-specific commands)."""
        return self._client

    def _connect(self) -> None:
        self._lines.port.open()
        try:
            if self.config.protocol == "zaber":
                self._lines.clear()
            self._client.connect()
        except Exception:
            self._lines.port.close()
            raise

    def _close(self) -> None:
        self._lines.port.close()

    def _state_now(self) -> StageState:
        position, idle, homed = self._client.status()
        return StageState(self.clock.now(), self.name, position, idle, homed)

    def _home(self) -> None:
        self._client.home()

    def _move_to(self, position: FloatArray) -> None:
        self._client.move_to(position)
