"""The ``TactileCamera`` role: a vision-based tactile sensor such as the DIGIT.

Stream modes and LED intensity are part of the interface (DIGIT: VGA 640x480 at 30/15 fps, QVGA
320x240 at 60/30 fps, LEDs 0-15 per channel; ``reference/tactile.md`` §1.3-1.4). Beyond the image
every camera keeps:

* an **orientation**: ``"raw"``, the sensor's rows and columns ((height, width, 3) of the stream
  mode), or ``"vendor"``, what the Digit's own interface returns (transposed and flipped:
  (width, height, 3), the gel's long side down the rows; ``digit-interface`` ``get_frame``);
* a **reference frame**, taken when connecting (the gel should be untouched then) and again on
  :meth:`TactileCamera.take_reference`: what contact perception subtracts;
* a **frame number** on every image, the source's running count: a frame read twice has the
  same number (it is not new), dropped frames leave gaps, counted in ``dropped_frames``.

:meth:`TactileCamera.read` returns the newest frame, checks its shape against the stream mode
(a :class:`~handsdk.interfaces.errors.ProtocolError` otherwise) and stamps its age.
"""

from __future__ import annotations

from abc import abstractmethod
from typing import ClassVar, Literal, Self

import cv2
import numpy as np
import numpy.typing as npt

from handsdk.interfaces.device import Clock, Device, State
from handsdk.interfaces.errors import ConfigurationError, NotConnectedError, ProtocolError, SafetyLimitError
from handsdk.interfaces.samples import CameraImage, stamped
from handsdk.interfaces.specs import CameraSpec, StreamMode

DIGIT_STREAMS = (
    StreamMode("VGA_30", 640, 480, 30),
    StreamMode("VGA_15", 640, 480, 15),
    StreamMode("QVGA_60", 320, 240, 60),
    StreamMode("QVGA_30", 320, 240, 30),
)
DIGIT_SPEC = CameraSpec(DIGIT_STREAMS, led_max=15, default_mode="QVGA_60")

Orientation = Literal["raw", "vendor"]
ORIENTATIONS: tuple[Orientation, ...] = ("raw", "vendor")


def to_vendor(raw: npt.NDArray[np.uint8]) -> npt.NDArray[np.uint8]:
    """A raw sensor frame in the vendor's orientation (transpose, then flip the rows)."""
    return np.asarray(cv2.rotate(raw, cv2.ROTATE_90_COUNTERCLOCKWISE), dtype=np.uint8)


def to_raw(vendor: npt.NDArray[np.uint8]) -> npt.NDArray[np.uint8]:
    """The inverse of :func:`to_vendor`."""
    return np.asarray(cv2.rotate(vendor, cv2.ROTATE_90_CLOCKWISE), dtype=np.uint8)


def frame_shape(mode: StreamMode, orientation: Orientation) -> tuple[int, int, int]:
    """(rows, columns, 3) of a frame of ``mode`` in ``orientation``."""
    return (mode.height, mode.width, 3) if orientation == "raw" else (mode.width, mode.height, 3)


def check_orientation(orientation: str) -> Orientation:
    if orientation not in ORIENTATIONS:
        raise ConfigurationError(f"orientation must be 'raw' or 'vendor', not {orientation!r}")
    return orientation


class TactileCamera(Device):
    """A tactile camera: timestamped, numbered images, a stream mode, LED intensity, a reference."""

    role: ClassVar[str] = "camera"

    def __init__(self, name: str, spec: CameraSpec, clock: Clock | None = None,
                 orientation: Orientation = "raw") -> None:
        super().__init__(name, clock)
        self._spec = spec
        self._mode = spec.mode(spec.default_mode)
        self._led = (spec.led_max,) * 3
        self._orientation = check_orientation(orientation)
        self._reference: CameraImage | None = None
        self._dropped = 0

    @property
    def spec(self) -> CameraSpec:
        return self._spec

    @property
    def stream_mode(self) -> StreamMode:
        return self._mode

    @property
    def orientation(self) -> Orientation:
        return self._orientation

    @property
    def frame_shape(self) -> tuple[int, int, int]:
        """(rows, columns, 3) every image of the current stream mode has."""
        return frame_shape(self._mode, self._orientation)

    @property
    def led_intensity(self) -> tuple[int, int, int]:
        return self._led

    @property
    def mm_per_pixel(self) -> float | None:
        """The gel's scale in the current stream mode's frames, where the backend knows it."""
        return None

    @property
    def dropped_frames(self) -> int:
        """Frames the source produced that never arrived, since connecting."""
        return self._dropped

    @property
    def reference(self) -> CameraImage:
        """The no-contact frame taken at connect (or by the last :meth:`take_reference`)."""
        if self._reference is None or self.state is State.CLOSED:
            raise NotConnectedError(f"{self.label} has no reference frame; call connect() first")
        return self._reference

    def connect(self) -> Self:
        if self.state is State.CLOSED:
            super().connect()
            try:
                self.take_reference()
            except BaseException:
                self.close()
                raise
        return self

    def take_reference(self) -> CameraImage:
        """Take a new reference frame (keep the gel untouched while it is taken)."""
        self._require_connected()
        reference = self._capture_reference()
        self._check_shape(reference)
        self._reference = reference
        return reference

    def set_stream_mode(self, name: str) -> StreamMode:
        self._require_connected()
        try:
            mode = self._spec.mode(name)
        except KeyError as err:
            raise ConfigurationError(f"{self.label}: {err.args[0]}") from err
        self._set_stream_mode(mode)
        self._mode = mode
        if self._reference is not None and self._reference.image.shape != self.frame_shape:
            self.take_reference()  # the old one is of another size
        return mode

    def set_led_intensity(self, rgb: tuple[int, int, int]) -> None:
        self._require_connected()
        if len(rgb) != 3 or any(not 0 <= int(c) <= self._spec.led_max for c in rgb):
            raise SafetyLimitError(f"{self.label}: LED intensity {rgb} outside 0..{self._spec.led_max}")
        levels = (int(rgb[0]), int(rgb[1]), int(rgb[2]))
        self._set_led_intensity(levels)
        self._led = levels

    def read(self) -> CameraImage:
        self._require_connected()
        image = self._read()
        self._check_shape(image)
        return stamped(image, self.clock.now())

    def _check_shape(self, image: CameraImage) -> None:
        if image.image.shape != self.frame_shape:
            raise ProtocolError(f"{self.label} gave a {image.image.shape} frame; stream mode "
                                f"{self._mode.name} ({self._orientation}) means {self.frame_shape}")

    # -- hooks for backends -----------------------------------------------------------------
    def _capture_reference(self) -> CameraImage:
        """The reference frame; default: the newest frame. Drivers average a few new ones."""
        return self._read()

    @abstractmethod
    def _read(self) -> CameraImage: ...

    @abstractmethod
    def _set_stream_mode(self, mode: StreamMode) -> None: ...

    @abstractmethod
    def _set_led_intensity(self, rgb: tuple[int, int, int]) -> None: ...
