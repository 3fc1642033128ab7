"""``VideoTactileCamera``: a tactile camera replayed from a video file (any format OpenCV reads).

Frame ``k`` of the file is stamped ``k / fps`` (the file's rate) and is what the camera serves
from then until the next; the frame number is ``k``. Time is the rig's: a video camera in a rig
with no other timebase installs its own, which ``rig.tick()`` walks frame by frame (one control
period each, as a recording's steps), else it follows the rig's clock from connect. Frames are
decoded on demand, forwards; going back reopens the file.

The stream mode is the Digit mode of the file's size and nearest rate (or ``stream_mode``); a
file whose frames are taller than wide is in the vendor's orientation. Mode and LED commands
change nothing in a recording; they are logged in ``commands``.
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar, Literal, Self

import cv2
import numpy as np
from pydantic import Field

from handsdk.backends import RigResources
from handsdk.config import DeviceConfig
from handsdk.interfaces.camera import DIGIT_SPEC, DIGIT_STREAMS, TactileCamera
from handsdk.interfaces.device import Clock
from handsdk.interfaces.errors import ConfigurationError, DeviceNotFoundError
from handsdk.interfaces.samples import CameraImage
from handsdk.interfaces.specs import StreamMode
from handsdk.replay.timebase import ReplayTimebase


class VideoReplayConfig(DeviceConfig):
    backend: Literal["video"] = "video"
    path: str = Field(description="the video file")
    stream_mode: str | None = Field(None, description="default: the Digit mode of the file's size and rate")
    loop: bool = Field(False, description="start again after the last frame (else it stays on it)")


def _probe(path: str) -> tuple[int, int, float, int]:
    cap = cv2.VideoCapture(path)
    try:
        if not cap.isOpened():
            raise DeviceNotFoundError(f"cannot open video {path!r}")
        ok, frame = cap.read()
        if not ok:
            raise DeviceNotFoundError(f"video {path!r} has no frames")
        fps = cap.get(cv2.CAP_PROP_FPS) or 30.0
        count = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
        return frame.shape[0], frame.shape[1], float(fps), max(count, 1)
    finally:
        cap.release()


def _mode_for(rows: int, cols: int, fps: float) -> tuple[StreamMode, Literal["raw", "vendor"]]:
    orientation: Literal["raw", "vendor"] = "vendor" if rows > cols else "raw"
    width, height = (rows, cols) if orientation == "vendor" else (cols, rows)
    modes = [m for m in DIGIT_STREAMS if (m.width, m.height) == (width, height)]
    if not modes:
        raise ConfigurationError(f"a {cols}x{rows} video is no Digit stream (640x480 or 320x240, either way up)")
    return min(modes, key=lambda m: abs(m.fps - fps)), orientation


class VideoTactileCamera(TactileCamera):
    """Serves a video file's frames on recorded (or the rig's) time."""

    backend: ClassVar[str] = "video"
    Config = VideoReplayConfig

    def __init__(self, name: str, path: str, stream_mode: str | None = None, loop: bool = False,
                 clock: Clock | None = None) -> None:
        rows, cols, fps, count = _probe(path)
        mode, orientation = _mode_for(rows, cols, fps)
        if stream_mode is not None:
            mode = DIGIT_SPEC.mode(stream_mode)
        self.path, self.fps, self.n_frames, self.loop = path, fps, count, loop
        self.timebase = ReplayTimebase(np.arange(count) / fps)
        spec = dataclasses.replace(DIGIT_SPEC, default_mode=mode.name)
        super().__init__(name, spec, clock=clock if clock is not None else self.timebase, orientation=orientation)
        self.commands: list[tuple[float, str, object]] = []
        self._cap: cv2.VideoCapture | None = None
        self._decoded = -1
        self._frame: CameraImage | None = None
        self._t0 = 0.0

    @classmethod
    def from_config(cls, name: str, config: VideoReplayConfig, resources: RigResources) -> Self:
        own = resources.timebase is None
        camera = cls(name, config.path, config.stream_mode, config.loop, None if own else resources.clock)
        if own:
            resources.timebase = camera.timebase
            resources.clock = camera.timebase
        return camera

    def _connect(self) -> None:
        self._t0 = 0.0 if self.clock is self.timebase else self.clock.now()
        self._reopen()

    def _reopen(self) -> None:
        if self._cap is not None:
            self._cap.release()
        self._cap = cv2.VideoCapture(self.path)
        if not self._cap.isOpened():
            raise DeviceNotFoundError(f"{self.label}: cannot open video {self.path!r}")
        self._decoded, self._frame = -1, None

    def _close(self) -> None:
        if self._cap is not None:
            self._cap.release()
            self._cap = None

    def _index_now(self) -> int:
        k = int(np.floor((self.clock.now() - self._t0) * self.fps + 1e-9))
        if self.loop:
            return k % self.n_frames
        return min(max(k, 0), self.n_frames - 1)

    def _read(self) -> CameraImage:
        k = self._index_now()
        if self._frame is not None and self._frame.frame_number == k:
            return self._frame
        if k < self._decoded or self._cap is None:
            self._reopen()
        cap = self._cap
        bgr = None
        while self._decoded < k and cap is not None:
            ok, got = cap.read()
            if not ok:  # the container's count was high: the last frame decoded is the last
                self.n_frames = max(self._decoded + 1, 1)
                k = self._decoded
                break
            bgr, self._decoded = got, self._decoded + 1
        if bgr is None:
            if self._frame is None:
                raise DeviceNotFoundError(f"{self.label}: video {self.path!r} ended")
            return self._frame
        image = np.asarray(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), dtype=np.uint8)
        self._frame = CameraImage(self._t0 + k / self.fps, self.name, image, self.stream_mode.name,
                                  frame_number=k)
        return self._frame

    def _set_stream_mode(self, mode: StreamMode) -> None:
        self.commands.append((self.clock.now(), "set_stream_mode", mode.name))
        if (mode.width, mode.height) != (self.stream_mode.width, self.stream_mode.height):
            raise ConfigurationError(f"{self.label}: the video is {self.stream_mode.name}; it cannot "
                                     f"be replayed as {mode.name}")

    def _set_led_intensity(self, rgb: tuple[int, int, int]) -> None:
        self.commands.append((self.clock.now(), "set_led_intensity", rgb))
