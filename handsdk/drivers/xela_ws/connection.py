"""``XelaConnection``: one websocket to one xela_server, shared by every module read from it.

One background thread holds the websocket (the ``websockets`` sync client), parses each broadcast
once and keeps the newest reading of every module in it, with its receive time; the
:class:`~handsdk.drivers.xela_ws.driver.XelaWsTactileArray` of each module only looks its reading
up. On the 18-module Allegro kit that is one parse per broadcast instead of eighteen.

What the thread promises:

* every message either parses or is counted in ``stats.bad`` (a parser bug too: any exception);
* a broadcast whose message number is not newer than the last one is dropped and counted
  (``duplicates``: the same number again; ``late``: an older one). A number far below the newest
  (more than :data:`REORDER_WINDOW`) is taken as the server's counter restarting;
* the server going away is retried with exponential backoff (``stats.reconnects``);
* if the thread dies anyway, ``failure`` says why and every module's ``read()`` raises
  :class:`DeviceFaultError` instead of serving its last reading forever
  (:class:`~handsdk.drivers._reader.SharedReader`, reference-counted like a serial port's reader).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple

from websockets.exceptions import WebSocketException
from websockets.sync.client import connect

from handsdk.drivers._reader import SharedReader
from handsdk.drivers.xela_ws.protocol import XelaSensorReading, parse_message
from handsdk.interfaces.device import Clock, MonotonicClock
from handsdk.interfaces.errors import ProtocolError

logger = logging.getLogger(__name__)

REORDER_WINDOW = 1000  # messages; an older number than newest - this is a restarted counter


class Received(NamedTuple):
    """A module's newest reading and when it arrived (s, on the connection's clock)."""

    received: float
    reading: XelaSensorReading


@dataclass
class XelaStats:
    """What one connection has seen since it was made.

    Attributes:
        messages: broadcasts accepted.
        bad: messages dropped because they did not parse.
        duplicates: broadcasts dropped because their message number was the newest again.
        late: broadcasts dropped because their number was older than the newest.
        reconnects: websocket reopened after the server went away.
    """

    messages: int = 0
    bad: int = 0
    duplicates: int = 0
    late: int = 0
    reconnects: int = 0


class XelaConnection(SharedReader):
    """The websocket to ``url`` and the newest reading of every module on it.

    Args:
        url: ``ws://host:port`` of xela_server.
        open_timeout: s to wait for the websocket to open.
        backoff_initial, backoff_max: s before the first reconnect try, and the longest wait.
        clock: stamps each reading's receive time.
    """

    def __init__(self, url: str, *, open_timeout: float = 2.0, backoff_initial: float = 0.1,
                 backoff_max: float = 5.0, clock: Clock | None = None) -> None:
        super().__init__(f"xela-ws {url}")
        self.url = url
        self.open_timeout = open_timeout
        self.backoff_initial = backoff_initial
        self.backoff_max = backoff_max
        self.clock: Clock = clock if clock is not None else MonotonicClock()
        self.stats = XelaStats()
        self._latest: dict[int, Received] = {}
        self._newest_number: int | None = None
        self._warned = -10.0

    def _on_start(self) -> None:
        with self._new:
            self._latest.clear()  # readings of an earlier session are not this one's
            self._newest_number = None

    def latest(self, sensor: int) -> Received | None:
        with self._new:
            return self._latest.get(sensor)

    def wait_for(self, predicate: Callable[[], bool], timeout: float) -> bool:
        """Block until ``predicate()`` or a thread failure, at most ``timeout`` s; the predicate's
        value (it runs under the connection's lock, so it may call :meth:`latest`)."""
        with self._new:
            self._new.wait_for(lambda: predicate() or self.failure is not None, timeout)
            return predicate()

    # -- the reader thread --------------------------------------------------------------------
    def _read_until_stopped(self) -> None:
        backoff = self.backoff_initial
        first = True
        while not self._stop.is_set():
            try:
                with connect(self.url, open_timeout=self.open_timeout) as socket:
                    if not first:
                        self.stats.reconnects += 1
                        logger.info("reconnected to xela_server at %s", self.url)
                    first = False
                    backoff = self.backoff_initial
                    with self._new:
                        self._newest_number = None  # a new session numbers from its Welcome
                    self._receive(socket)
            except (OSError, WebSocketException, TimeoutError) as err:
                logger.debug("websocket %s: %s", self.url, err)
            if not self._stop.wait(backoff):
                backoff = min(2.0 * backoff, self.backoff_max)

    def _receive(self, socket: Any) -> None:
        while not self._stop.is_set():
            try:
                text = socket.recv(timeout=0.1)
            except TimeoutError:
                continue
            try:
                self.on_message(text, self.clock.now())
            except Exception as err:  # a parser bug must cost one message, not the thread
                self._count_bad(f"{type(err).__name__}: {err}")

    def on_message(self, text: str | bytes, received: float) -> None:
        """Take one message received at ``received`` (the thread's step; public for tests)."""
        try:
            broadcast = parse_message(text)
        except ProtocolError as err:
            self._count_bad(str(err))
            return
        with self._new:
            if broadcast is None:  # "Welcome"
                self._newest_number = None
                return
            number, newest = broadcast.message, self._newest_number
            if newest is not None and newest - REORDER_WINDOW <= number <= newest:
                if number == newest:
                    self.stats.duplicates += 1
                else:
                    self.stats.late += 1
                return
            self._newest_number = number
            self.stats.messages += 1
            for sensor, reading in broadcast.sensors.items():
                self._latest[sensor] = Received(received, reading)
            self._new.notify_all()

    def _count_bad(self, why: str) -> None:
        self.stats.bad += 1
        now = time.monotonic()
        if now - self._warned >= 1.0:  # a flood of bad messages must not flood the log
            self._warned = now
            logger.warning("xela_server %s: dropped a message (%d so far): %.200s", self.url,
                           self.stats.bad, why)
