"""``UskinSerialTactileArray``: one uSkin module read from the lab's serial board.

A :class:`UskinBoardLink` owns one port: a reader thread feeds its bytes to the
:class:`~handsdk.drivers.uskin_serial.protocol.UskinParser` and keeps the newest frame of every
(board, sensor). Several arrays on one board share one link (through the rig's resources, keyed by
port). An unplugged cable does not stop the process: the port reopens with backoff
(:class:`~handsdk.drivers._serial.ReconnectingPort`), the parser drops its partial frame, and
``read()`` keeps returning the newest frame, whose ``age`` tells how stale it is.

>>> import numpy as np
>>> from handsdk.sim.emulators.uskin_serial import UskinBoardEmulator, rest_counts
>>> board = UskinBoardEmulator({0: rest_counts()})
>>> board.start()
>>> with UskinSerialTactileArray("index", UskinSerialConfig(port=board.path)) as tip:
...     tip.read().counts.shape
(24, 3)
>>> board.close()
"""

from __future__ import annotations

import logging
import threading
from typing import Any, ClassVar

import numpy as np

from handsdk.drivers._serial import ReconnectingPort
from handsdk.drivers.uskin_serial.config import UskinSerialConfig
from handsdk.drivers.uskin_serial.protocol import ParserStats, UskinFrame, UskinParser
from handsdk.interfaces.device import Clock, MonotonicClock
from handsdk.interfaces.errors import (
    ConfigurationError,
    DeviceFaultError,
    DeviceNotFoundError,
    DeviceTimeoutError,
    ProtocolError,
)
from handsdk.interfaces.tactile import RawTactile, TactileArray
from handsdk.layouts import load_layout

logger = logging.getLogger(__name__)


class UskinBoardLink:
    """One serial port, its reader thread and the newest frame of each (board, sensor).

    Reference-counted: :meth:`acquire` starts the thread on first use, :meth:`release` stops it
    on last. If the thread dies anyway, ``failure`` says why, and the modules' ``read()`` raise
    :class:`DeviceFaultError` rather than serve their last frame forever.
    """

    def __init__(self, config: UskinSerialConfig, clock: Clock | None = None) -> None:
        self.clock: Clock = clock if clock is not None else MonotonicClock()
        self.port = ReconnectingPort(config.port, config.baudrate, timeout=0.02,
                                     backoff_initial=config.backoff_initial,
                                     backoff_max=config.backoff_max)
        self.parser = UskinParser()
        self._latest: dict[tuple[int, int], tuple[float, UskinFrame]] = {}
        self._new_frame = threading.Condition()
        self._users = 0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.failure: str | None = None

    @property
    def stats(self) -> ParserStats:
        return self.parser.stats

    def acquire(self) -> None:
        if self._users == 0:
            with self._new_frame:
                self._latest.clear()  # frames of an earlier session are not this one's
                self.failure = None
            self.parser.reset()
            self.port.open()
            self._stop.clear()
            self._thread = threading.Thread(target=self._run, name=f"uskin-reader {self.port.url}",
                                            daemon=True)
            self._thread.start()
        self._users += 1

    def release(self) -> None:
        self._users = max(0, self._users - 1)
        if self._users == 0 and self._thread is not None:
            self._stop.set()
            self._thread.join(timeout=2.0)
            self._thread = None
            self.port.close()

    def latest(self, board: int | None, sensor: int) -> tuple[float, UskinFrame] | None:
        """(receive time, frame) of the newest frame from that sensor, or None."""
        with self._new_frame:
            if board is not None:
                return self._latest.get((board, sensor))
            found = [item for (b, s), item in self._latest.items() if s == sensor]
            return max(found, key=lambda item: item[0]) if found else None

    def wait_newer(self, board: int | None, sensor: int, than: float, timeout: float) -> bool:
        """Block until a frame of that sensor received after ``than`` arrives (or the thread
        dies); False on timeout."""
        with self._new_frame:
            return self._new_frame.wait_for(
                lambda: self.failure is not None
                or ((item := self.latest(board, sensor)) is not None and item[0] > than), timeout)

    def _run(self) -> None:
        try:
            self._read_frames()
        except BaseException as err:  # anything, so that no module serves stale frames silently
            logger.exception("uskin reader of %s died", self.port.url)
            with self._new_frame:
                self.failure = f"the reader thread of {self.port.url} died: {err!r}"
                self._new_frame.notify_all()

    def _read_frames(self) -> None:
        failures = self.port.failures
        while not self._stop.is_set():
            # the first byte of a period's frames wakes the read; the rest arrived with it, and
            # taking it too hands the parser whole frames (its fast path)
            data = self.port.read(8192)
            if data:
                data += self.port.read_waiting()
            if self.port.failures != failures:  # the port was lost: the partial frame is gone
                failures = self.port.failures
                self.parser.reset()
            if not data:
                continue
            frames = self.parser.feed(data)
            if frames:
                now = self.clock.now()
                with self._new_frame:
                    for frame in frames:
                        self._latest[(frame.board, frame.sensor)] = (now, frame)
                    self._new_frame.notify_all()


class UskinSerialTactileArray(TactileArray):
    """A uSkin module on the lab's serial board (frame format: ``docs/protocols/uskin-serial.md``).

    Args:
        name: array name in the rig (``"index"``).
        config: port, board and sensor id, layout.
        link: a shared board link (several modules on one port); made here if None.
    """

    backend: ClassVar[str] = "uskin_serial"
    Config = UskinSerialConfig

    def __init__(self, name: str, config: UskinSerialConfig, clock: Clock | None = None,
                 link: UskinBoardLink | None = None) -> None:
        super().__init__(name, load_layout(config.layout), clock)
        self.config = config
        self._link = link if link is not None else UskinBoardLink(config, self.clock)
        self._last_read = -np.inf

    @classmethod
    def from_config(cls, name: str, config: UskinSerialConfig, resources: Any) -> UskinSerialTactileArray:
        link = resources.get_or_create(f"uskin_serial:{config.port}",
                                       lambda: UskinBoardLink(config, resources.clock))
        return cls(name, config, resources.clock, link)

    @property
    def stats(self) -> ParserStats:
        """Frames accepted and dropped on this module's port (shared by the board's modules)."""
        return self._link.stats

    @property
    def reconnects(self) -> int:
        """How many times the port was reopened after being lost."""
        return self._link.port.reconnects

    def _connect(self) -> None:
        self._link.acquire()
        cfg = self.config
        found = self._link.wait_newer(cfg.board_id, cfg.sensor_id, -np.inf, cfg.connect_timeout)
        if not found or self._link.failure is not None:
            self._link.release()
            why = self._link.failure or (
                f"no frames from board {cfg.board_id if cfg.board_id is not None else 'any'} "
                f"sensor {cfg.sensor_id} on {cfg.port} within {cfg.connect_timeout} s (dropped: {self.stats})")
            raise DeviceNotFoundError(f"{self.label}: {why}. Check the port, baud rate and sensor id.")
        item = self._link.latest(cfg.board_id, cfg.sensor_id)
        mismatch = None if item is None else self._mismatch(item[1])
        if mismatch is not None:
            self._link.release()
            raise ConfigurationError(f"{mismatch}; set `layout` to a layout of that many taxels")

    def _mismatch(self, frame: UskinFrame) -> str | None:
        """Why ``frame`` does not fit this module's layout, or None."""
        n = frame.counts.shape[0]
        if n == self.layout.n_taxels:
            return None
        return (f"{self.label}: board {frame.board} sensor {frame.sensor} on {self.config.port} sends "
                f"{n} taxels, but layout {self.layout.name!r} has {self.layout.n_taxels}")

    def _close(self) -> None:
        self._link.release()

    def _read(self) -> RawTactile:
        if self._link.failure is not None:
            raise DeviceFaultError(f"{self.label}: {self._link.failure}; close() and connect() again")
        item = self._link.latest(self.config.board_id, self.config.sensor_id)
        if item is None:
            raise DeviceTimeoutError(f"{self.label}: no frame received yet on {self.config.port}")
        received, frame = item
        mismatch = self._mismatch(frame)
        if mismatch is not None:  # the board changed since connect (another module plugged in)
            raise ProtocolError(mismatch)
        self._last_read = received
        return RawTactile(received, frame.counts.astype(np.float64))

    def _wait_next(self) -> None:
        cfg = self.config
        fresh = self._link.wait_newer(cfg.board_id, cfg.sensor_id, self._last_read, cfg.frame_timeout)
        if self._link.failure is not None:
            raise DeviceFaultError(f"{self.label}: {self._link.failure}; close() and connect() again")
        if not fresh:
            raise DeviceTimeoutError(f"{self.label}: no new frame within {cfg.frame_timeout} s on "
                                     f"{cfg.port}; is the board streaming (cable, power)?")
