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

from typing import Any, ClassVar

import numpy as np

from handsdk.drivers._reader import SharedReader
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


class UskinBoardLink(SharedReader):
    """One serial port, its reader thread and the newest frame of each (board, sensor).

    Reference-counted (:class:`~handsdk.drivers._reader.SharedReader`): if the thread dies
    anyway, ``failure`` says why, and the modules' ``read()`` raise :class:`DeviceFaultError`
    rather than serve their last frame forever.
    """

    def __init__(self, config: UskinSerialConfig, clock: Clock | None = None) -> None:
        super().__init__(f"uskin-reader {config.port}")
        self.clock: Clock = clock if clock is not None else MonotonicClock()
        self.port = ReconnectingPort(config.port, config.baudrate, timeout=0.02,
                                     backoff_initial=config.backoff_initial,
                                     backoff_max=config.backoff_max)
        self.parser = UskinParser()
        self._latest: dict[tuple[int, int], tuple[float, UskinFrame]] = {}

    @property
    def stats(self) -> ParserStats:
        return self.parser.stats

    def _on_start(self) -> None:
        with self._new:
            self._latest.clear()  # frames of an earlier session are not this one's
        self.parser.reset()
        self.port.open()

    def _on_stop(self) -> None:
        self.port.close()

    def latest(self, board: int | None, sensor: int) -> tuple[float, UskinFrame] | None:
        """(receive time, frame) of the newest frame from that sensor, or None."""
        with self._new:
            if board is not None:
                return self._latest.get((board, sensor))
            found = [item for (b, s), item in self._latest.items() if s == sensor]
            return max(found, key=lambda item: item[0]) if found else None

    def wait_newer(self, board: int | None, sensor: int, than: float, timeout: float) -> bool:
        """Block until a frame of that sensor received after ``than`` arrives (or the thread
        dies); False on timeout."""
        with self._new:
            return self._new.wait_for(
                lambda: self.failure is not None
                or ((item := self.latest(board, sensor)) is not None and item[0] > than), timeout)

    def _read_until_stopped(self) -> None:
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
                with self._new:
                    for frame in frames:
                        self._latest[(frame.board, frame.sensor)] = (now, frame)
                    self._new.notify_all()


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
