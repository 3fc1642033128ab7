"""``ZaberClient``: Zaber ASCII, one command per axis, each reply matched by device, axis and
message id, so a late or duplicated reply is never taken for another command's.

A three-axis move is checked whole before any axis is sent: each target must fit the axis's own
travel (``limit.min`` .. ``limit.max``, read at connect, in microsteps). If the device still
rejects one axis, every axis is stopped before the rejection is raised, so no axis is left moving
alone. ``stop`` is the protocol's own command, sent to every axis [S10][S11].
"""

from __future__ import annotations

import logging
import time

import numpy as np

from handsdk.drivers._serial import LinePort
from handsdk.drivers.xyz_stage import zaber
from handsdk.drivers.xyz_stage.config import XyzSerialStageConfig
from handsdk.interfaces.errors import DeviceTimeoutError, HandsdkError, ProtocolError, SafetyLimitError
from handsdk.interfaces.samples import FloatArray

logger = logging.getLogger(__name__)

AXIS_NAMES = "xyz"


class ZaberClient:
    """Zaber ASCII devices on a :class:`LinePort`; positions in m."""

    def __init__(self, lines: LinePort, config: XyzSerialStageConfig, where: str) -> None:
        self.lines = lines
        self.config = config
        self.where = where
        self.microsteps = np.array(config.microsteps)
        self.travel_steps: list[tuple[int, int] | None] = [None, None, None]
        self._next_id = 0

    def request(self, device: int, axis: int, text: str, faults: bool = True) -> zaber.ZaberReply:
        """Send one command and return its reply; alerts, info lines and other replies are skipped.

        Raises:
            ZaberRejectedError: the device answered RJ.
            DeviceFaultError: the reply carries a fault flag (F*), unless ``faults`` is False.
            DeviceTimeoutError: no reply in time.
        """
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
            if (reply.kind == "reply" and reply.message_id == command.message_id
                    and reply.device == device and reply.axis == axis):
                if faults or not reply.is_ok:
                    reply.raise_for_fault(self.where)
                return reply
        raise DeviceTimeoutError(f"{self.where}: no reply from Zaber device {device} axis {axis} to "
                                 f"{text!r} within {self.config.reply_timeout} s (cable, baud rate, "
                                 f"device address?)")

    def connect(self) -> None:
        for index, (device, axis) in enumerate(self.config.zaber_axes):
            self.request(device, axis, "get pos")
            self.travel_steps[index] = self._travel(device, axis)

    def _travel(self, device: int, axis: int) -> tuple[int, int] | None:
        """The axis's (limit.min, limit.max) in microsteps; None where the device has no such
        settings (then only the soft limits apply)."""
        try:
            low = self.request(device, axis, "get limit.min").value
            high = self.request(device, axis, "get limit.max").value
        except (zaber.ZaberRejectedError, DeviceTimeoutError) as err:
            logger.warning("%s: device %d axis %d gives no travel limits (%s); only the soft "
                           "limits apply", self.where, device, axis, err)
            return None
        return low, high

    def home(self) -> None:
        for device, axis in self.config.zaber_axes:
            self.request(device, axis, "home")

    def targets(self, position: FloatArray) -> list[int]:
        """Microsteps for ``position`` (m), every axis checked against its travel first.

        Raises:
            SafetyLimitError: an axis's target is outside its device's travel; nothing was sent.
        """
        steps = np.rint(position / self.microsteps).astype(np.int64).tolist()
        for name, target, travel in zip(AXIS_NAMES, steps, self.travel_steps):
            if travel is not None and not travel[0] <= target <= travel[1]:
                raise SafetyLimitError(f"{self.where}: {name} target {target} microsteps is outside "
                                       f"the device's travel {travel[0]} .. {travel[1]}; nothing moved")
        return list(steps)

    def move_to(self, position: FloatArray) -> None:
        steps = self.targets(position)
        try:
            for (device, axis), target in zip(self.config.zaber_axes, steps):
                self.request(device, axis, f"move abs {target}")
        except HandsdkError:
            self._stop_all_quietly()  # no axis may go on alone
            raise

    def stop(self) -> None:
        """``stop`` on every axis; the first failure is raised after all were tried."""
        failure: HandsdkError | None = None
        for device, axis in self.config.zaber_axes:
            try:
                self.request(device, axis, "stop", faults=False)  # a faulted axis is stopped too
            except HandsdkError as err:
                failure = failure or err
        if failure is not None:
            raise failure

    def _stop_all_quietly(self) -> None:
        try:
            self.stop()
        except HandsdkError as err:
            logger.error("%s: stopping after a failed move failed too: %s", self.where, err)

    def status(self) -> tuple[FloatArray, bool, bool]:
        position = np.zeros(3)
        idle = homed = True
        for index, (device, axis) in enumerate(self.config.zaber_axes):
            reply = self.request(device, axis, "get pos")
            position[index] = reply.value * self.microsteps[index]
            idle &= not reply.is_busy
            homed &= reply.warning not in zaber.NOT_HOMED_FLAGS
        return position, idle, homed
