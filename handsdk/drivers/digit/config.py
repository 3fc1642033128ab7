"""Configuration of one Digit (or any OpenCV video source run as one)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from handsdk.config import DeviceConfig
from handsdk.interfaces.camera import DIGIT_STREAMS
from handsdk.tactile.digit_contact import DIGIT_QVGA_MM_PER_PIXEL


class DigitConfig(DeviceConfig):
    """Which camera, which stream, how to read it.

    >>> DigitConfig(serial="D20396").stream_mode
    'QVGA_60'
    """

    backend: Literal["digit"] = "digit"
    serial: str | None = Field(None, description="the Digit's serial number (on its back); found in sysfs")
    source: str | None = Field(None, description="instead of a serial: a device node (/dev/video2), a "
                               "camera index ('0'), a video file or a stream URL, opened with OpenCV")
    stream_mode: str = Field("QVGA_60", description="VGA_30, VGA_15, QVGA_60 or QVGA_30 (reference §1.3)")
    orientation: Literal["vendor", "raw"] = Field(
        "vendor", description="vendor: as digit-interface returns frames (transposed and flipped, "
        "portrait); raw: as the sensor streams them")
    led_intensity: tuple[int, int, int] = Field((15, 15, 15), description="R, G, B, 0-15 each")
    firmware_revision: int | None = Field(
        None, description="override the revision read from sysfs (200 = 2.00: per-LED intensity); "
        "a source given as a node or URL is taken as >= 200")
    mm_per_pixel: float = Field(DIGIT_QVGA_MM_PER_PIXEL, gt=0, description="the gel's scale at QVGA (the Stick Roller's "
                                "Digit, reference/tactile.md §3.1); perception's x, y are in mm by it")
    reference_frames: int = Field(5, ge=1, le=100, description="frames whose per-pixel median is the "
                                  "reference at connect (a 5-frame median, as the Stick Roller code)")
    connect_timeout: float = Field(5.0, gt=0, description="s to wait for the first frames")
    stall_timeout: float = Field(1.0, gt=0, description="s without a frame before read() gives up")
    reconnect_interval: float = Field(0.5, gt=0, description="s between reopening tries after a failure")
    pace_files: bool = Field(True, description="serve a video file at its frame rate, as if live")

    @model_validator(mode="after")
    def _one_source(self) -> DigitConfig:
        if (self.serial is None) == (self.source is None):
            raise ValueError("give exactly one of 'serial' and 'source'")
        if self.stream_mode not in {m.name for m in DIGIT_STREAMS}:
            raise ValueError(f"unknown stream mode {self.stream_mode!r}; known: "
                             f"{', '.join(m.name for m in DIGIT_STREAMS)}")
        if any(not 0 <= c <= 15 for c in self.led_intensity):
            raise ValueError(f"LED intensities {self.led_intensity} outside 0..15")
        return self
