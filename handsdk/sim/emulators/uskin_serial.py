"""Emulator of the lab's uSkin serial board on a pseudo-terminal, with fault injection.

The board streams one frame per sensor per period (format: :mod:`handsdk.drivers.uskin_serial.protocol`,
shared with the driver so both ends use one table). Counts come from any callable returning
(n_taxels, 3) counts, e.g. ``lambda: world.taxel_counts("index")`` for a MuJoCo-backed board, or
:func:`rest_counts` for a board at rest.

Frames go out either from a background thread at ``rate_hz`` (:meth:`start`) or one period at a time
(:meth:`emit`), which keeps tests deterministic. Faults are queued and applied to the next frames:
noise bytes, bad checksums, truncated frames, skipped sequence numbers, duplicated and late frames,
stalls and unplug/replug.

>>> import numpy as np
>>> board = UskinBoardEmulator({0: lambda: np.full((24, 3), 30000.0)})
>>> board.emit()  # one frame per sensor
1
>>> board.close()
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Mapping

import numpy as np
import numpy.typing as npt

from handsdk.drivers.uskin_serial.protocol import HEADER_SIZE, SEQUENCE_MODULO, encode_frame
from handsdk.sim.emulators._pty import PtyDevice

logger = logging.getLogger(__name__)

CountsSource = Callable[[], npt.ArrayLike]


def rest_counts(n_taxels: int = 24, rest: tuple[float, float, float] = (32768.0, 32768.0, 30000.0),
                noise_counts: float = 0.0, seed: int = 0) -> CountsSource:
    """A counts source at rest, with optional white noise (counts, std)."""
    rng = np.random.default_rng(seed)
    base = np.tile(np.asarray(rest, dtype=np.float64), (n_taxels, 1))

    def source() -> npt.NDArray[np.float64]:
        return base + rng.normal(0.0, noise_counts, base.shape) if noise_counts else base

    return source


class UskinBoardEmulator:
    """One board: a pty, one counts source per sensor id.

    Args:
        sensors: sensor id -> counts source.
        board_id: the board id written in every frame.
        rate_hz: frames per second per sensor when running in the background.
        seed: for the noise bytes.
    """

    def __init__(self, sensors: Mapping[int, CountsSource], board_id: int = 1, rate_hz: float = 1000.0,
                 seed: int = 0, name: str = "ttyUSKIN0") -> None:
        self.sensors = dict(sensors)
        self.board_id = board_id
        self.rate_hz = rate_hz
        self.device = PtyDevice(name)
        self.frames_sent = 0
        self._sequence = {sensor: 0 for sensor in self.sensors}
        self._rng = np.random.default_rng(seed)
        self._lock = threading.Lock()
        self._bad_checksum = 0
        self._truncate = 0
        self._skip = 0
        self._repeat = 0
        self._late = 0
        self._sent: dict[int, list[bytes]] = {sensor: [] for sensor in self.sensors}  # recent frames
        self._noise: list[int] = []
        self._stall_until = 0.0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    @property
    def path(self) -> str:
        """What the driver opens."""
        return self.device.path

    # -- faults -----------------------------------------------------------------------------
    def inject_noise(self, n_bytes: int) -> None:
        """Send ``n_bytes`` random bytes before the next frame."""
        with self._lock:
            self._noise.append(n_bytes)

    def inject_bad_checksum(self, n_frames: int = 1) -> None:
        """Corrupt one reading byte of each of the next ``n_frames`` frames (CRC left as it was)."""
        with self._lock:
            self._bad_checksum += n_frames

    def inject_truncated(self, n_frames: int = 1) -> None:
        """Cut each of the next ``n_frames`` frames short (half of it goes out)."""
        with self._lock:
            self._truncate += n_frames

    def inject_gap(self, n_frames: int = 1) -> None:
        """Skip ``n_frames`` sequence numbers on every sensor, as if frames were lost on the way."""
        with self._lock:
            self._skip += n_frames

    def inject_duplicate(self, n_frames: int = 1) -> None:
        """Send each sensor's previous frame again, as is, after each of the next ``n_frames``."""
        with self._lock:
            self._repeat += n_frames

    def inject_late(self, frames_behind: int = 3) -> None:
        """After the next frame of each sensor, send again the one ``frames_behind`` before it
        (an old reading arriving late)."""
        with self._lock:
            self._late = frames_behind

    def stall(self, seconds: float) -> None:
        """Send nothing for ``seconds`` (background mode), as a board whose firmware hangs."""
        self._stall_until = time.monotonic() + seconds

    def unplug(self) -> None:
        self.device.unplug()

    def replug(self) -> None:
        self.device.replug()

    # -- streaming ----------------------------------------------------------------------------
    def emit(self) -> int:
        """Send one frame per sensor now (faults applied); returns the frames written."""
        written = 0
        for sensor, source in self.sensors.items():
            with self._lock:
                data = self._next_frame(sensor, source)
            if self.device.write(data) > 0:
                written += 1
        self.frames_sent += written
        return written

    def _next_frame(self, sensor: int, source: CountsSource) -> bytes:
        if self._skip:
            for key in self._sequence:
                self._sequence[key] = (self._sequence[key] + self._skip) % SEQUENCE_MODULO
            self._skip = 0
        frame = clean = encode_frame(self.board_id, sensor, self._sequence[sensor], source())
        self._sequence[sensor] = (self._sequence[sensor] + 1) % SEQUENCE_MODULO
        prefix = b"".join(self._rng.bytes(n) for n in self._noise)
        self._noise.clear()
        if self._bad_checksum:
            self._bad_checksum -= 1
            corrupt = bytearray(frame)
            corrupt[HEADER_SIZE] ^= 0x01
            frame = bytes(corrupt)
        elif self._truncate:
            self._truncate -= 1
            frame = frame[: len(frame) // 2]
        sent = self._sent.setdefault(sensor, [])
        sent.append(clean)
        del sent[:-64]
        suffix = b""
        if self._repeat:
            self._repeat -= 1
            suffix = clean
        elif self._late and len(sent) > self._late:
            suffix = sent[-1 - self._late]
            self._late = 0
        return prefix + frame + suffix

    def start(self) -> None:
        """Stream in a background thread at ``rate_hz``."""
        if self._thread is None:
            self._stop.clear()
            self._thread = threading.Thread(target=self._run, name="uskin-board-emulator", daemon=True)
            self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None

    def _run(self) -> None:
        period = 1.0 / self.rate_hz
        next_time = time.monotonic()
        while not self._stop.is_set():
            now = time.monotonic()
            if now < next_time:
                self._stop.wait(next_time - now)
                continue
            next_time = max(next_time + period, now - 10 * period)  # never burst after a pause
            if now >= self._stall_until and self.device.is_plugged:
                self.emit()

    def close(self) -> None:
        self.stop()
        self.device.close()
