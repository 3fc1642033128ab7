"""A camera read in its own thread: the newest frame, numbered, with drops, stalls and reconnects.

:class:`FrameGrabber` owns one ``cv2.VideoCapture`` (or anything with its ``read``/``get``/
``set``/``release``) and reads it continuously, so a reader always gets the newest frame rather
than one that queued in the driver's buffers. Per frame it keeps the arrival time (stamped on the
rig's clock), a running frame number and the frames that went missing before it: a gap of more than
1.5 frame periods counts ``round(gap x fps) - 1`` dropped frames and skips their numbers. The
gap is measured on the source's own timestamps where they are trustworthy (a V4L2 device's
buffer times, a file's presentation times), else on arrival times, whose jitter (a network
stream delivered in bursts, a loaded machine) only gaps of more than 2.5 periods outlast; gaps
and stalls are wall time whatever the rig's clock (a real camera in a simulated rig still
streams in real time).

When the source fails (a read error, end of stream: an unplugged camera, a dropped connection)
the capture is released and reopened every ``reconnect_interval`` s; frames then go on with
their numbers. :meth:`FrameGrabber.newest` raises instead of handing out a stale frame:
:class:`DeviceTimeoutError` when no frame came for ``stall_timeout`` s, :class:`DeviceNotFoundError`
while the source is gone, :class:`ProtocolError` while it sends frames of the wrong size (those
are counted in ``bad_frames`` and never shown).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import cv2
import numpy as np
import numpy.typing as npt

from handsdk.interfaces.device import Clock, MonotonicClock
from handsdk.interfaces.errors import DeviceNotFoundError, DeviceTimeoutError, ProtocolError

logger = logging.getLogger(__name__)

Image = npt.NDArray[np.uint8]
ARRIVAL_GAP_PERIODS = 2.5  # frame periods a gap between arrivals must exceed to count drops


class Capture(Protocol):
    """What the grabber needs of a ``cv2.VideoCapture``."""

    def read(self) -> tuple[bool, Any]: ...

    def get(self, prop: int) -> float: ...

    def set(self, prop: int, value: float) -> bool: ...

    def release(self) -> None: ...


Opener = Callable[[], Capture | None]  # None: the source cannot be opened (now)


@dataclass(frozen=True)
class Grabbed:
    """One frame as it arrived: RGB, (rows, columns, 3) uint8."""

    image: Image
    timestamp: float
    frame_number: int


@dataclass(frozen=True)
class GrabberStats:
    frames: int  # frames presented
    dropped: int  # frames the source produced that never arrived
    bad_frames: int  # frames of the wrong size, not presented
    reconnects: int  # reopenings after a failure


class FrameGrabber:
    """Reads ``open_capture()``'s capture in a thread; see the module docstring.

    Args:
        open_capture: makes a fresh, opened capture, or None if the source is not there.
        fps: the stream's nominal rate (drop detection; pacing).
        shape: (rows, columns) frames must have as they come from the source.
        convert: applied to each accepted BGR frame (colour order, orientation); must copy.
        device_timestamps: measure gaps on ``CAP_PROP_POS_MSEC`` (V4L2 buffers, files).
        pace: hand frames out no faster than ``fps`` (a file read as if live).
        loop: at the end of the source start it again at once (a file), rather than treat it as lost.
    """

    def __init__(self, open_capture: Opener, fps: float, shape: tuple[int, int],
                 convert: Callable[[Image], Image], *, clock: Clock | None = None,
                 stall_timeout: float = 1.0, reconnect_interval: float = 0.5,
                 device_timestamps: bool = False, pace: bool = False, loop: bool = False,
                 label: str = "camera") -> None:
        self._open = open_capture
        self.fps, self.shape, self._convert = float(fps), shape, convert
        self.clock = clock or MonotonicClock()
        self.stall_timeout, self.reconnect_interval = stall_timeout, reconnect_interval
        self.device_timestamps, self.pace, self.loop, self.label = device_timestamps, pace, loop, label
        self._cap: Capture | None = None
        self._cap_lock = threading.Lock()
        self._new = threading.Condition()
        self._newest: Grabbed | None = None
        self._last_wall = -np.inf  # time.monotonic() of the newest frame
        self._gone: str | None = None
        self._bad: str | None = None
        self._frames = self._dropped = self._bad_frames = self._reconnects = 0
        self._number = -1
        self._last_source_time: float | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    # -- lifecycle --------------------------------------------------------------------------
    def start(self) -> None:
        """Open the source (DeviceNotFoundError if it cannot be) and start reading."""
        cap = self._open()
        if cap is None:
            raise DeviceNotFoundError(f"{self.label}: cannot open the video source")
        self._cap = cap
        self._last_wall = time.monotonic()
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name=f"grab:{self.label}", daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        with self._cap_lock:
            if self._cap is not None:
                self._cap.release()
                self._cap = None
        with self._new:
            self._new.notify_all()

    def control(self, action: Callable[[Capture], object]) -> object:
        """Run ``action`` on the open capture between two reads (V4L2 controls)."""
        with self._cap_lock:
            if self._cap is None:
                raise DeviceNotFoundError(f"{self.label}: the video source is gone (reconnecting)")
            return action(self._cap)

    def expect(self, shape: tuple[int, int], fps: float) -> None:
        """Frames from now on have ``shape`` and come at ``fps`` (a new stream mode)."""
        with self._new:
            self.shape, self.fps = shape, float(fps)
            self._last_source_time = None
            self._newest = None
            self._last_wall = time.monotonic()

    # -- reading ----------------------------------------------------------------------------
    @property
    def stats(self) -> GrabberStats:
        return GrabberStats(self._frames, self._dropped, self._bad_frames, self._reconnects)

    def newest(self) -> Grabbed:
        """The newest frame, or the typed error of why there is none fresh."""
        with self._new:
            return self._fresh()

    def wait_new(self, after: int, timeout: float) -> Grabbed:
        """The first frame numbered above ``after``; waits up to ``timeout`` s (wall time)."""
        deadline = time.monotonic() + timeout
        with self._new:
            while self._newest is None or self._newest.frame_number <= after:
                if self._bad is not None or self._gone is not None:
                    self._fresh()  # raises: wrong frames or no source, rather than waiting
                remaining = deadline - time.monotonic()
                if remaining <= 0 or self._stop.is_set():
                    self._fresh()
                    raise DeviceTimeoutError(f"{self.label}: no new frame within {timeout:.2f} s")
                self._new.wait(min(remaining, 0.05))
            return self._fresh()

    def _fresh(self) -> Grabbed:
        if self._bad is not None:
            raise ProtocolError(f"{self.label}: {self._bad}")
        if self._gone is not None:
            raise DeviceNotFoundError(f"{self.label}: {self._gone}; reconnecting every "
                                      f"{self.reconnect_interval:.1f} s")
        silent = time.monotonic() - self._last_wall
        if silent > self.stall_timeout or self._newest is None:
            if self._newest is None and silent <= self.stall_timeout:
                raise DeviceTimeoutError(f"{self.label}: no frame yet")
            raise DeviceTimeoutError(f"{self.label}: no frame for {silent:.2f} s (stream stalled)")
        return self._newest

    # -- the thread -------------------------------------------------------------------------
    def _run(self) -> None:
        next_due = time.monotonic()
        while not self._stop.is_set():
            if self._cap is None and not self._reopen():
                continue
            with self._cap_lock:
                cap = self._cap
                ok, frame = cap.read() if cap is not None else (False, None)
                source_ms = cap.get(cv2.CAP_PROP_POS_MSEC) if ok and self.device_timestamps and cap else 0.0
            if not ok or frame is None:
                if not (self.loop and self._restart()):
                    self._lose("the video source stopped sending (unplugged, or the stream ended)")
                continue
            if self.pace:
                next_due = max(next_due + 1.0 / self.fps, time.monotonic())
                self._stop.wait(max(0.0, next_due - time.monotonic()))
            wall = time.monotonic()
            self._accept(frame, wall, source_ms / 1e3 if self.device_timestamps else wall)

    def _accept(self, frame: Any, wall: float, source_time: float) -> None:
        rows, cols = frame.shape[:2]
        with self._new:
            self._gone = None
            if (rows, cols) != self.shape:
                self._bad_frames += 1
                self._bad = (f"frames are {cols}x{rows}, the stream mode is {self.shape[1]}x{self.shape[0]} "
                             "(wrong resolution)")
                self._new.notify_all()
                return
            self._bad = None
            missed = 0
            if self._last_source_time is not None:
                gap = source_time - self._last_source_time
                if gap > (1.5 if self.device_timestamps else ARRIVAL_GAP_PERIODS) / self.fps:
                    missed = round(gap * self.fps) - 1
            self._last_source_time = source_time
            self._dropped += missed
            self._number += 1 + missed
            self._frames += 1
            self._newest = Grabbed(self._convert(frame), self.clock.now(), self._number)
            self._last_wall = wall
            self._new.notify_all()

    def _lose(self, reason: str) -> None:
        with self._cap_lock:
            if self._cap is not None:
                self._cap.release()
                self._cap = None
        with self._new:
            if self._gone is None:
                logger.warning("%s: %s", self.label, reason)
            self._gone = reason
            self._last_source_time = None
            self._new.notify_all()

    def _restart(self) -> bool:
        """Reopen at once (a file at its end); the next frame's time is not a gap."""
        cap = self._open()
        if cap is None:
            return False
        with self._cap_lock:
            if self._cap is not None:
                self._cap.release()
            self._cap = cap
        with self._new:
            self._last_source_time = None
        self._reconnects += 1
        return True

    def _reopen(self) -> bool:
        if self._stop.wait(self.reconnect_interval):
            return False
        cap = self._open()
        if cap is None:
            return False
        with self._cap_lock:
            self._cap = cap
        self._reconnects += 1
        logger.info("%s: reconnected", self.label)
        return True
