"""The ``TactileCamera`` role: a vision-based tactile sensor such as the DIGIT.

Stream modes and LED intensity are part of the interface (DIGIT: VGA 640x480 at 30/15 fps, QVGA
320x240 at 60/30 fps, LEDs 0-15 per channel; ``reference/tactile.md`` §1.3-1.4). Backends come with
the Digit issue; this defines the contract they implement.
"""

from __future__ import annotations

from abc import abstractmethod
from typing import ClassVar

from handsdk.interfaces.device import Clock, Device
from handsdk.interfaces.errors import SafetyLimitError
from handsdk.interfaces.samples import CameraImage, stamped
from handsdk.interfaces.specs import CameraSpec, StreamMode

DIGIT_STREAMS = (
    StreamMode("VGA_30", 640, 480, 30),
    StreamMode("VGA_15", 640, 480, 15),
    StreamMode("QVGA_60", 320, 240, 60),
    StreamMode("QVGA_30", 320, 240, 30),
)


class TactileCamera(Device):
    """A tactile camera: timestamped images, a stream mode, LED intensity."""

    role: ClassVar[str] = "camera"

    def __init__(self, name: str, spec: CameraSpec, clock: Clock | None = None) -> None:
        super().__init__(name, clock)
        self._spec = spec
        self._mode = spec.mode(spec.default_mode)
        self._led = (spec.led_max,) * 3

    @property
    def spec(self) -> CameraSpec:
        return self._spec

    @property
    def stream_mode(self) -> StreamMode:
        return self._mode

    @property
    def led_intensity(self) -> tuple[int, int, int]:
        return self._led

    def set_stream_mode(self, name: str) -> StreamMode:
        self._require_connected()
        mode = self._spec.mode(name)
        self._set_stream_mode(mode)
        self._mode = mode
        return mode

    def set_led_intensity(self, rgb: tuple[int, int, int]) -> None:
        self._require_connected()
        if len(rgb) != 3 or any(not 0 <= int(c) <= self._spec.led_max for c in rgb):
            raise SafetyLimitError(f"{self.label}: LED intensity {rgb} outside 0..{self._spec.led_max}")
        self._set_led_intensity(tuple(int(c) for c in rgb))  # type: ignore[arg-type]
        self._led = tuple(int(c) for c in rgb)  # type: ignore[assignment]

    def read(self) -> CameraImage:
        self._require_connected()
        image = self._read()
        return stamped(image, self.clock.now())

    @abstractmethod
    def _read(self) -> CameraImage: ...

    @abstractmethod
    def _set_stream_mode(self, mode: StreamMode) -> None: ...

    @abstractmethod
    def _set_led_intensity(self, rgb: tuple[int, int, int]) -> None: ...
