"""``DigitCamera``: a DIGIT through OpenCV's V4L2 capture, or any OpenCV video source run as one.

What the device needs (``reference/tactile.md`` §1.2-1.4): the stream mode is set as resolution
first, then frame rate (a resolution change resets the rate to the highest); LED intensity goes
through the V4L2 zoom control, ``r << 8 | g << 4 | b`` (0-15 each) on firmware 2.00 and later,
one level for all three before (sent as 0-255, ``level x 17``). Frames come BGR from OpenCV and
are handed out RGB, in the vendor's orientation unless ``orientation: raw``.

A ``source`` that is a file or a URL (an MJPEG stream such as ``handsdk emulate digit``) is
opened with OpenCV's FFmpeg backend with open and read timeouts, so the same capture path runs
without a device (a file is served at its frame rate and starts again at its end, as if live);
such a source serves one stream mode (the configured one, checked on every
frame) and has no LEDs to set. Capture, drop counting, stall and reconnect are
:class:`~handsdk.drivers.digit.capture.FrameGrabber`'s.

>>> from handsdk.sim.emulators.digit_stream import DigitStreamEmulator, synthetic_frames
>>> server = DigitStreamEmulator(synthetic_frames()); server.start()
>>> with DigitCamera("thumb", DigitConfig(source=server.url)) as digit:
...     digit.read().image.shape, digit.reference.image.shape
((320, 240, 3), (320, 240, 3))
>>> server.close()
"""

from __future__ import annotations

import dataclasses
import os
import re
import sys
from collections.abc import Callable
from typing import ClassVar, Self

import cv2
import numpy as np

from handsdk.backends import RigResources
from handsdk.drivers.digit.capture import Capture, FrameGrabber, Grabbed, GrabberStats, Image, Opener
from handsdk.drivers.digit.config import DigitConfig
from handsdk.drivers.digit.discovery import DigitInfo, find_digit
from handsdk.interfaces.camera import DIGIT_SPEC, TactileCamera, to_vendor
from handsdk.interfaces.device import Clock
from handsdk.interfaces.errors import ConfigurationError, DeviceTimeoutError, ProtocolError
from handsdk.interfaces.samples import CameraImage
from handsdk.interfaces.specs import StreamMode

PER_LED_REVISION = 200  # firmware 2.00: independent R, G, B intensities (reference §1.4)
_V4L2_NODE = re.compile(r"^(/dev/video\d+|\d+)$")


def led_control_value(rgb: tuple[int, int, int], revision: int) -> int:
    """The zoom-control value that sets the LEDs (reference §1.4).

    >>> led_control_value((15, 15, 15), 200), led_control_value((1, 2, 3), 200)
    (4095, 291)
    """
    r, g, b = rgb
    if revision >= PER_LED_REVISION:
        return (r << 8) | (g << 4) | b
    if not r == g == b:
        raise ConfigurationError(f"firmware revision {revision} has one intensity for all LEDs; "
                                 f"{rgb} needs firmware 2.00 or later")
    return r * 17


def apply_stream_mode(cap: Capture, mode: StreamMode) -> None:
    """Resolution, then frame rate, as the device requires; ProtocolError if it refuses."""
    cap.set(cv2.CAP_PROP_FRAME_WIDTH, mode.width)
    cap.set(cv2.CAP_PROP_FRAME_HEIGHT, mode.height)
    cap.set(cv2.CAP_PROP_FPS, mode.fps)
    got = (int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)), int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT)))
    if got != (mode.width, mode.height):
        raise ProtocolError(f"the camera streams {got[0]}x{got[1]} after asking for {mode.name} "
                            f"({mode.width}x{mode.height})")


def is_camera(source: str) -> bool:
    """A device node or a camera index (not a file or a URL)."""
    return bool(_V4L2_NODE.match(source))


def is_v4l2(source: str) -> bool:
    """A camera read through V4L2 (Linux), whose stream mode and LEDs can be set."""
    return is_camera(source) and sys.platform.startswith("linux")


def open_source(source: str, timeout: float) -> cv2.VideoCapture | None:
    """An opened capture of a camera (V4L2 on Linux), a file or a URL; None if it does not open."""
    if is_camera(source):
        api = cv2.CAP_V4L2 if is_v4l2(source) else cv2.CAP_ANY
        cap = cv2.VideoCapture(int(source) if source.isdigit() else source, api)
    else:
        ms = int(timeout * 1000)
        cap = cv2.VideoCapture(source, cv2.CAP_FFMPEG,
                               [cv2.CAP_PROP_OPEN_TIMEOUT_MSEC, ms, cv2.CAP_PROP_READ_TIMEOUT_MSEC, ms])
    if not cap.isOpened():
        cap.release()
        return None
    return cap


class DigitCamera(TactileCamera):
    """A DIGIT (or an OpenCV source standing in for one).

    Args:
        name: camera name in the rig.
        config: serial or source, stream mode, orientation, LEDs, timeouts.
        clock: stamps arrival times.
        sysfs: where discovery looks (tests point it at a built tree).
        open_capture: how a source is opened (default :func:`open_source`; tests pass a fake
            capture to check what is sent to a V4L2 device).
    """

    backend: ClassVar[str] = "digit"
    Config = DigitConfig

    def __init__(self, name: str, config: DigitConfig, clock: Clock | None = None, *,
                 sysfs: str = "/sys",
                 open_capture: Callable[[str, float], Capture | None] = open_source) -> None:
        spec = dataclasses.replace(DIGIT_SPEC, default_mode=config.stream_mode)
        super().__init__(name, spec, clock, config.orientation)
        self.config = config
        self._led = tuple(config.led_intensity)  # type: ignore[assignment]
        self._sysfs = sysfs
        self._open_capture = open_capture
        self.info: DigitInfo | None = None
        self._grabber: FrameGrabber | None = None
        self._last_number = -1

    @classmethod
    def from_config(cls, name: str, config: DigitConfig, resources: RigResources) -> Self:
        return cls(name, config, resources.clock)

    # -- what we are talking to -------------------------------------------------------------
    @property
    def source(self) -> str:
        """The device node, index, file or URL opened."""
        if self.info is not None:
            return self.info.device
        return str(self.config.source)

    @property
    def controllable(self) -> bool:
        """A V4L2 device: stream modes and LEDs can be set."""
        return is_v4l2(self.source)

    @property
    def revision(self) -> int:
        if self.config.firmware_revision is not None:
            return self.config.firmware_revision
        return self.info.revision if self.info is not None else PER_LED_REVISION

    @property
    def mm_per_pixel(self) -> float:
        """``mm_per_pixel`` of the configuration (at QVGA), scaled to the stream mode."""
        return self.config.mm_per_pixel * 320.0 / self.stream_mode.width

    @property
    def stats(self) -> GrabberStats:
        """Frames presented, dropped, of the wrong size, and reconnections since connecting."""
        if self._grabber is None:
            return GrabberStats(0, 0, 0, 0)
        return self._grabber.stats

    # -- lifecycle --------------------------------------------------------------------------
    def _connect(self) -> None:
        if self.config.serial is not None:
            self.info = find_digit(self.config.serial, self._sysfs)
        source = self.source
        file_source = not self.controllable and os.path.isfile(source)
        mode = self.stream_mode
        self._grabber = FrameGrabber(
            self._opener(source), mode.fps, (mode.height, mode.width), self._convert, clock=self.clock,
            stall_timeout=self.config.stall_timeout, reconnect_interval=self.config.reconnect_interval,
            device_timestamps=self.controllable or file_source,
            pace=file_source and self.config.pace_files, loop=file_source, label=self.label)
        self._grabber.start()
        try:
            self._last_number = self._grabber.wait_new(-1, self.config.connect_timeout).frame_number
        except BaseException:
            self._grabber.close()
            raise

    def _opener(self, source: str) -> Opener:
        def open_and_configure() -> Capture | None:
            # the read timeout outlasts the stall timeout: a stall shows first as a timeout
            cap: Capture | None = self._open_capture(source, 2.0 * self.config.stall_timeout)
            if cap is not None and self.controllable:
                apply_stream_mode(cap, self.stream_mode)
                cap.set(cv2.CAP_PROP_ZOOM, led_control_value(self.led_intensity, self.revision))
            return cap

        return open_and_configure

    def _close(self) -> None:
        if self._grabber is not None:
            self._grabber.close()
            self._grabber = None

    def _convert(self, bgr: Image) -> Image:
        rgb = np.asarray(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), dtype=np.uint8)
        return to_vendor(rgb) if self.orientation == "vendor" else rgb

    # -- frames -----------------------------------------------------------------------------
    def _image(self, grabbed: Grabbed) -> CameraImage:
        self._dropped = self.stats.dropped
        self._last_number = grabbed.frame_number
        return CameraImage(grabbed.timestamp, self.name, grabbed.image, self.stream_mode.name,
                           frame_number=grabbed.frame_number)

    def _read(self) -> CameraImage:
        return self._image(self._live().newest())

    def wait_for_frame(self, timeout: float | None = None) -> CameraImage:
        """The next frame newer than the last one returned (blocks up to ``timeout`` s)."""
        self._require_connected()
        limit = self.config.stall_timeout if timeout is None else timeout
        image = self._image(self._live().wait_new(self._last_number, limit))
        self._check_shape(image)
        return image

    def _capture_reference(self) -> CameraImage:
        """The per-pixel median of ``reference_frames`` new frames."""
        grabber = self._live()
        frames = []
        number = self._last_number
        for _ in range(self.config.reference_frames):
            got = grabber.wait_new(number, self.config.connect_timeout)
            frames.append(got.image)
            number = got.frame_number
        median = np.median(np.stack(frames), axis=0).astype(np.uint8) if len(frames) > 1 else frames[0]
        return CameraImage(got.timestamp, self.name, median, self.stream_mode.name, frame_number=number)

    def _live(self) -> FrameGrabber:
        if self._grabber is None:
            raise DeviceTimeoutError(f"{self.label} has no capture running")
        return self._grabber

    # -- controls ---------------------------------------------------------------------------
    def _set_stream_mode(self, mode: StreamMode) -> None:
        if mode == self.stream_mode:
            return
        if not self.controllable:
            raise ConfigurationError(f"{self.label}: {self.source} serves its own stream "
                                     f"({self.stream_mode.name}); stream modes are set on a V4L2 device")
        grabber = self._live()

        def switch(cap: Capture) -> None:  # between two reads: no frame of the old size follows
            apply_stream_mode(cap, mode)
            grabber.expect((mode.height, mode.width), mode.fps)

        grabber.control(switch)

    def _set_led_intensity(self, rgb: tuple[int, int, int]) -> None:
        if not self.controllable:
            raise ConfigurationError(f"{self.label}: {self.source} has no LEDs to set (not a V4L2 device)")
        value = led_control_value(rgb, self.revision)
        self._live().control(lambda cap: cap.set(cv2.CAP_PROP_ZOOM, value))
