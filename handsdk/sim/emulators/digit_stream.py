"""An emulated Digit on loopback: its frames as an MJPEG stream over HTTP, with faults.

A real Digit is a UVC camera that the driver reads with ``cv2.VideoCapture``; this serves the same
frames (raw sensor orientation, 320x240 at 60 fps by default) as ``multipart/x-mixed-replace``
JPEGs at ``http://127.0.0.1:<port>/stream.mjpg``, which OpenCV's FFmpeg backend opens like a
camera, so the driver's capture path (decode, orientation, frame numbers, drops, stalls,
reconnects) runs in CI without a device.

Frames come from a :data:`FrameSource`: either a loop of RGB frames in the vendor's orientation,
encoded once when the server starts (the stream then costs no rendering):

* :func:`rendered_frames`: MuJoCo renders of the Digit bench (a stick pressed and rolled across
  the gel, :mod:`handsdk.sim.digit_bench`);
* :func:`synthetic_frames`: the same shader on an analytic stick indentation (no OpenGL needed);
* :func:`video_frames`: a recorded video, looped;

or :class:`LiveFrames`, the Digit of a running MuJoCo scene rendered once per frame period, so
the driver, unchanged, closes a control loop around the simulated physics.

Faults (:class:`StreamFaults`, changeable while serving): ``stall`` (connections stay open and
nothing is sent), ``drop(n)`` (the next ``n`` frames are never sent), ``wrong_resolution``
(connections opened while it is set get frames of another size: a camera that came back in
another mode; OpenCV scales a size change within one stream away), ``disconnect(refuse_for)``
(every connection is closed now and new ones are refused for a while: an unplug).
"""

from __future__ import annotations

import logging
import math
import socket
import threading
import time
from collections.abc import Callable, Sequence
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

import cv2
import mujoco
import numpy as np
import numpy.typing as npt

from handsdk.interfaces.camera import DIGIT_SPEC, to_raw
from handsdk.interfaces.errors import ConfigurationError, DeviceNotFoundError
from handsdk.interfaces.specs import StreamMode

logger = logging.getLogger(__name__)

Image = npt.NDArray[np.uint8]
FrameSource = Sequence[Image] | Callable[[], Image]  # a loop, or the frame of now (vendor orientation)
BOUNDARY = "digitframe"


def synthetic_frames(n: int = 30, seed: int = 0) -> list[Image]:
    """A stick (2.5 mm radius) pressed 0.3 mm into the gel, rolling across it and back over ``n``
    frames; shaded without MuJoCo."""
    from handsdk.sim.digit_bench import STICK_RADIUS
    from handsdk.sim.digit_render import GelShader

    shader = GelShader(seed=seed)
    o = shader.optics
    p = o.metres_per_pixel
    x = (np.arange(o.cols) + 0.5 - o.cols / 2) * p
    y = (np.arange(o.rows) + 0.5 - o.rows / 2) * p
    frames = []
    for k in range(n):
        phase = 2 * math.pi * k / n
        offset, angle, depth = 0.004 * math.sin(phase), 0.3 * math.sin(phase / 2), 3e-4
        across = -np.sin(angle) * x[None, :] + np.cos(angle) * y[:, None] - offset
        bottom = STICK_RADIUS - depth
        h = np.sqrt(np.clip(STICK_RADIUS**2 - across**2, 0.0, None)) - bottom
        frames.append(shader.shade(np.clip(h, 0.0, None).astype(np.float32)))
    return frames


def rendered_frames(n: int = 60, shape: str = "stick", seed: int = 0) -> list[Image]:
    """MuJoCo renders of the Digit bench over ``n`` frames: the object pressed and rolled (needs
    OpenGL: ``MUJOCO_GL=egl``)."""
    from handsdk.sim.digit_bench import DigitBench

    bench = DigitBench(shape, seed=seed)  # type: ignore[arg-type]
    try:
        frames = []
        for k in range(n):
            phase = 2 * math.pi * k / n
            bench.press(0.004 * math.sin(phase), 0.0, 0.3 * math.sin(phase / 2),
                        1.0 + 0.8 * math.cos(phase), settle=0.05)
            frames.append(bench.render())
        return frames
    finally:
        bench.close()


def video_frames(path: str, limit: int = 600) -> list[Image]:
    """Up to ``limit`` frames of a video file, RGB, as stored (vendor orientation expected)."""
    cap = cv2.VideoCapture(path)
    frames: list[Image] = []
    try:
        while len(frames) < limit:
            ok, bgr = cap.read()
            if not ok:
                break
            frames.append(np.asarray(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), dtype=np.uint8))
    finally:
        cap.release()
    if not frames:
        raise DeviceNotFoundError(f"no frames in video {path!r}")
    return frames


@dataclass
class StreamFaults:
    """What goes wrong, switchable while serving."""

    stall: bool = False
    wrong_resolution: bool = False
    _to_drop: int = 0
    _refuse_until: float = 0.0
    _generation: int = 0
    _lock: threading.Lock = field(default_factory=threading.Lock)

    def drop(self, n: int) -> None:
        """Never send the next ``n`` frames."""
        with self._lock:
            self._to_drop += n

    def disconnect(self, refuse_for: float = 1.0) -> None:
        """Close every connection now and refuse new ones for ``refuse_for`` s (an unplug)."""
        with self._lock:
            self._generation += 1
            self._refuse_until = time.monotonic() + refuse_for

    def take_drop(self) -> bool:
        with self._lock:
            if self._to_drop > 0:
                self._to_drop -= 1
                return True
            return False

    @property
    def refusing(self) -> bool:
        return time.monotonic() < self._refuse_until

    @property
    def generation(self) -> int:
        return self._generation


class DigitStreamEmulator:
    """Serves frames as MJPEG on loopback at the stream mode's rate.

    Args:
        frames: vendor-orientation RGB frames (rows = the mode's width), looped, or a callable
            giving the frame of now (:class:`LiveFrames`); sent raw, as the sensor streams them.
        mode: the stream mode served (default QVGA_60).
        port: 0 picks a free one.
        quality: JPEG quality.
    """

    def __init__(self, frames: FrameSource, mode: StreamMode | str = "QVGA_60", port: int = 0,
                 quality: int = 90) -> None:
        self.mode = DIGIT_SPEC.mode(mode) if isinstance(mode, str) else mode
        self._params = [cv2.IMWRITE_JPEG_QUALITY, quality]
        self._wrong_size = (self.mode.width * 2, self.mode.height * 2) if self.mode.width < 640 else (320, 240)
        self._live = frames if callable(frames) else None
        self._loop: list[tuple[bytes, bytes]] = []
        if not callable(frames):
            if not frames:
                raise ConfigurationError("the Digit emulator needs at least one frame")
            self._loop = [self._jpegs(f, wrong=True) for f in frames]
        self.faults = StreamFaults()
        self.frames_sent = 0
        self._wrong_clients = 0
        self._latest: tuple[int, bytes, bytes | None] = (-1, b"", None)  # sequence, JPEG, wrong-size JPEG
        self._cond = threading.Condition()
        self._stop = threading.Event()
        self._server = ThreadingHTTPServer(("127.0.0.1", port), self._handler())
        self._server.daemon_threads = True
        self._threads: list[threading.Thread] = []

    def _encode(self, raw_rgb: Image) -> bytes:
        ok, data = cv2.imencode(".jpg", cv2.cvtColor(raw_rgb, cv2.COLOR_RGB2BGR), self._params)
        if not ok:
            raise ConfigurationError("JPEG encoding failed")
        return bytes(data)

    def _jpegs(self, frame: Image, wrong: bool) -> tuple[bytes, bytes]:
        """The frame as sent, and (when ``wrong``) as sent at the wrong size."""
        expected = (self.mode.width, self.mode.height, 3)
        if frame.shape != expected:
            raise ConfigurationError(f"frame {frame.shape} is not a {self.mode.name} frame in the "
                                     f"vendor's orientation {expected}")
        raw = to_raw(frame)
        bad = self._encode(np.asarray(cv2.resize(raw, self._wrong_size), dtype=np.uint8)) if wrong else b""
        return self._encode(raw), bad

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self._server.server_address[1]}/stream.mjpg"

    def start(self) -> None:
        for target in (self._server.serve_forever, self._produce):
            thread = threading.Thread(target=target, name="digit-emulator", daemon=True)
            thread.start()
            self._threads.append(thread)

    def close(self) -> None:
        self._stop.set()
        self.faults.disconnect(0.0)
        with self._cond:
            self._cond.notify_all()
        self._server.shutdown()
        self._server.server_close()
        for thread in self._threads:
            thread.join(timeout=2.0)

    def __enter__(self) -> DigitStreamEmulator:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- the clock of the stream --------------------------------------------------------------
    def _produce(self) -> None:
        try:
            self._stream()
        except Exception:  # the thread's end: the clients then see a stalled stream
            logger.exception("digit emulator: the frame source failed; no more frames")
        finally:
            close = getattr(self._live, "close", None)
            if close is not None:
                close()  # in this thread, which made the live source's rendering context

    def _frame(self, k: int) -> tuple[bytes, bytes | None]:
        if self._live is None:
            return self._loop[k % len(self._loop)]
        normal, wrong = self._jpegs(self._live(), wrong=self._wrong_clients > 0)
        return normal, wrong or None

    def _stream(self) -> None:
        period = 1.0 / self.mode.fps
        start = time.monotonic()
        k = 0
        while not self._stop.is_set():
            due = start + k * period
            self._stop.wait(max(0.0, due - time.monotonic()))
            if time.monotonic() - due > 5 * period:  # far behind (the machine paused us): resync
                start, k = time.monotonic(), 0
            k += 1
            f = self.faults
            if f.stall or f.take_drop():
                continue
            normal, wrong = self._frame(k)
            with self._cond:
                self._latest = (self._latest[0] + 1, normal, wrong)
                self._cond.notify_all()

    def _next(self, after: int, generation: int) -> tuple[int, bytes, bytes | None] | None:
        """The first frame published after ``after``; None when this connection must end."""
        with self._cond:
            while self._latest[0] <= after:
                if self._stop.is_set() or self.faults.generation != generation:
                    return None
                self._cond.wait(0.05)
            if self.faults.generation != generation:
                return None
            return self._latest

    def _handler(self) -> Any:
        emulator = self

        class Handler(BaseHTTPRequestHandler):
            def do_GET(self) -> None:
                if self.path.split("?")[0] != "/stream.mjpg":
                    self.send_error(404)
                    return
                if emulator.faults.refusing:
                    self.close_connection = True
                    self.connection.shutdown(socket.SHUT_RDWR)
                    return
                generation = emulator.faults.generation
                wrong = emulator.faults.wrong_resolution
                self.send_response(200)
                self.send_header("Content-Type", f"multipart/x-mixed-replace; boundary={BOUNDARY}")
                self.send_header("Cache-Control", "no-cache")
                self.end_headers()
                seen = emulator._latest[0]
                with emulator._cond:
                    emulator._wrong_clients += wrong
                try:
                    while (item := emulator._next(seen, generation)) is not None:
                        seen, normal, bad = item
                        jpeg = bad if wrong else normal
                        if not jpeg:
                            continue  # made before this connection asked for wrong sizes
                        self.wfile.write(f"--{BOUNDARY}\r\nContent-Type: image/jpeg\r\n"
                                         f"Content-Length: {len(jpeg)}\r\n\r\n".encode())
                        self.wfile.write(jpeg + b"\r\n")
                        self.wfile.flush()
                        emulator.frames_sent += 1
                except (BrokenPipeError, ConnectionResetError):
                    return
                finally:
                    with emulator._cond:
                        emulator._wrong_clients -= wrong
                self.close_connection = True
                try:
                    self.connection.shutdown(socket.SHUT_RDWR)
                except OSError:
                    pass

            def log_message(self, format: str, *args: Any) -> None:
                logger.debug("digit emulator: " + format, *args)

        return Handler


class LiveFrames:
    """The frame of now of a running MuJoCo scene's Digit, for :class:`DigitStreamEmulator`.

    Called from the emulator's thread, which makes its own rendering context on the first call
    (an OpenGL context belongs to the thread that made it). Whoever steps the scene and the
    emulator share ``lock``, so no frame is drawn halfway through a physics step.
    """

    def __init__(self, scene: Any, camera: str = "digit_camera", gel: str = "gel",
                 lock: AbstractContextManager[Any] | None = None, **camera_options: Any) -> None:
        self.scene, self._names, self._options = scene, (camera, gel), camera_options
        self.lock: AbstractContextManager[Any] = lock if lock is not None else nullcontext()
        self._camera: Any = None

    def __call__(self) -> Image:
        from handsdk.sim.camera_backend import MujocoTactileCamera

        with self.lock:
            if self._camera is None:
                self._camera = MujocoTactileCamera("emulated", self.scene, *self._names, **self._options)
                self._camera.connect()
            return np.asarray(self._camera.read().image)

    def close(self) -> None:
        if self._camera is not None:
            self._camera.close()
            self._camera = None


def _rendering_errors() -> tuple[type[Exception], ...]:
    """What MuJoCo's renderer raises where no OpenGL context can be made (EGL, GLFW, OSMesa)."""
    errors: list[type[Exception]] = [RuntimeError, mujoco.FatalError]
    try:
        from OpenGL.error import Error as OpenGLError  # PyOpenGL, which mujoco's contexts use

        errors.append(OpenGLError)
    except ImportError:
        pass
    return tuple(errors)


def make_frames(source: str, n: int = 60, seed: int = 0) -> list[Image]:
    """``"render"`` (MuJoCo, falls back to synthetic without OpenGL), ``"synthetic"``, or a video path."""
    if source == "synthetic":
        return synthetic_frames(n, seed)
    if source == "render":
        try:
            return rendered_frames(n, seed=seed)
        except _rendering_errors() as err:  # no OpenGL context on this machine
            logger.warning("MuJoCo rendering unavailable (%s); serving synthetic frames", err)
            return synthetic_frames(n, seed)
    return video_frames(source)


