"""Configuration of a serial XYZ stage: which protocol, which port, travel and resolution."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, PositiveFloat, model_validator

from handsdk.config import DeviceConfig


class XyzSerialStageConfig(DeviceConfig):
    """A three-axis stage on one serial port, speaking Zaber ASCII or GRBL.

    >>> XyzSerialStageConfig(protocol="grbl", port="/dev/ttyACM0").resolution
    1e-05
    """

    backend: Literal["xyz_stage"] = "xyz_stage"
    protocol: Literal["zaber", "grbl"] = Field(description="zaber: Zaber ASCII devices (one per "
                                               "axis or one 3-axis controller); grbl: a GRBL gantry")
    port: str = Field(description="device path or pyserial URL (/dev/serial/by-id/... survives replug)")
    baudrate: int = Field(115200, gt=0, description="bit/s; 115200 for current Zaber devices and GRBL >= 0.9")
    lower: tuple[float, float, float] = Field((0.0, 0.0, 0.0), description="m, soft limits, stage frame")
    upper: tuple[float, float, float] = Field((0.05, 0.05, 0.05), description="m, soft limits")
    resolution: float = Field(1e-5, gt=0, le=1e-4, description="m; targets are rounded to it (the "
                              "seeds' stage steps 0.1 mm, so it must be 0.1 mm or finer)")
    max_speed: float = Field(0.01, gt=0, description="m/s, the speed moves are commanded at")
    reply_timeout: float = Field(1.0, gt=0, description="s for a reply to one line; none: lost reply")
    home_timeout: float = Field(60.0, gt=0, description="s a homing cycle may take")
    zaber_axes: tuple[tuple[int, int], tuple[int, int], tuple[int, int]] = Field(
        ((1, 1), (2, 1), (3, 1)), description="(device address, axis) for x, y, z; three single-axis "
        "devices by default, ((1, 1), (1, 2), (1, 3)) for one 3-axis controller")
    zaber_microstep: PositiveFloat | tuple[PositiveFloat, PositiveFloat, PositiveFloat] = Field(
        0.49609375e-6, description="m per microstep, one for all axes or one per axis (x, y, z); "
        "product specific (this default is the zaber_device README's example)")
    zaber_checksums: bool = Field(False, description="append :CC checksums to commands")
    grbl_boot_timeout: float = Field(2.5, gt=0, description="s to wait for the welcome line after "
                                     "opening (the DTR reset of an Arduino takes about 2 s)")
    grbl_hold_timeout: float = Field(5.0, gt=0, description="s a feed hold may take to bring the "
                                     "gantry to rest before stop() resets Grbl anyway")
    grbl_unlock: bool = Field(False, description="send $X instead of homing when Grbl boots in "
                              "Alarm; only if the position is known some other way")

    @property
    def microsteps(self) -> tuple[float, float, float]:
        """m per microstep on x, y, z."""
        step = self.zaber_microstep
        return step if isinstance(step, tuple) else (step, step, step)

    @model_validator(mode="after")
    def _limits_ordered(self) -> XyzSerialStageConfig:
        if any(lo >= hi for lo, hi in zip(self.lower, self.upper)):
            raise ValueError(f"lower {self.lower} must be below upper {self.upper} on every axis")
        if len(set(self.zaber_axes)) != 3:
            raise ValueError(f"zaber_axes {self.zaber_axes} name one (device, axis) twice")
        return self
