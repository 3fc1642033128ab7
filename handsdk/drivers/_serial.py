"""The one pyserial helper every serial driver shares: open by URL, reopen with backoff.

Ports are opened with :func:`serial.serial_for_url`, so a driver takes ``/dev/ttyUSB0``,
``/dev/serial/by-id/...``, ``socket://127.0.0.1:PORT`` (an emulator), ``loop://`` and ``spy://``
(a hex trace on stderr) unchanged (pyserial ``serial/__init__.py``).

:class:`ReconnectingPort` survives unplug and replug: a read or write that fails closes the port and
the next call tries to reopen it, waiting longer after each failed try (exponential backoff), so a
cable pulled mid-stream degrades the stream instead of killing the process. Framing stays out of the
port (pyserial's ``threaded.Packetizer`` idea): callers feed the bytes to a parser.

This module imports nothing from handsdk but the errors and the clock.
"""

from __future__ import annotations

import logging
import threading
import time

import serial

from handsdk.interfaces.device import Clock, MonotonicClock
from handsdk.interfaces.errors import DeviceNotFoundError, DeviceTimeoutError

logger = logging.getLogger(__name__)


WRITE_TIMEOUT = 0.5  # s: the least time a write may block before the port counts as lost


def open_serial(url: str, baudrate: int, timeout: float, *, dsrdtr_off: bool = False) -> serial.SerialBase:
    """Open ``url`` with pyserial.

    Args:
        url: device path or pyserial URL.
        baudrate: bit/s.
        timeout: s, read timeout. Writes may block for longer (``WRITE_TIMEOUT`` at least): a
            short read timeout keeps a reader responsive, but a write that waits a few tens of
            ms for the far end to drain its buffer (a loaded host, a busy adapter) is not a
            lost port.
        dsrdtr_off: open with DTR low, so an Arduino-based controller (GRBL) is not reset by the
            open (gnea/grbl issue #160). Ignored by URL handlers that have no DTR.

    Raises:
        DeviceNotFoundError: nothing can be opened there.
    """
    try:
        port = serial.serial_for_url(url, baudrate=baudrate, timeout=timeout,
                                     write_timeout=max(timeout, WRITE_TIMEOUT), do_not_open=True)
        if dsrdtr_off:
            try:
                port.dtr = False
            except (AttributeError, ValueError, serial.SerialException):  # URL handlers without DTR
                pass
        port.open()
    except (serial.SerialException, OSError, ValueError) as err:
        raise DeviceNotFoundError(f"cannot open serial port {url!r}: {err}. Is the device plugged in "
                                  f"and the URL right (see `handsdk devices`)?") from err
    return port


class ReconnectingPort:
    """A serial port that reopens itself after a failure, with exponential backoff.

    ``read()`` never raises for a lost device: it returns ``b""`` while the port is down and tries to
    reopen when the backoff has run out. ``write()`` raises :class:`DeviceTimeoutError` when the port
    is down, since a command that did not go out must not pass silently.

    Args:
        url: see :func:`open_serial`.
        baudrate: bit/s.
        timeout: s, read timeout of one ``read()``.
        backoff_initial: s, wait before the first reopen try.
        backoff_max: s, longest wait between tries.
        clock: where the backoff's "now" comes from.

    >>> port = ReconnectingPort("loop://", 115200, timeout=0.01)
    >>> port.open(); port.write(b"hi"); port.read(2)
    b'hi'
    >>> port.close()
    """

    def __init__(self, url: str, baudrate: int, timeout: float = 0.05, *, backoff_initial: float = 0.05,
                 backoff_max: float = 2.0, dsrdtr_off: bool = False, clock: Clock | None = None) -> None:
        self.url = url
        self.baudrate = baudrate
        self.timeout = timeout
        self.backoff_initial = backoff_initial
        self.backoff_max = backoff_max
        self.dsrdtr_off = dsrdtr_off
        self.clock: Clock = clock if clock is not None else MonotonicClock()
        self.reconnects = 0
        self.failures = 0
        self._port: serial.SerialBase | None = None
        self._backoff = backoff_initial
        self._next_try = 0.0
        self._lock = threading.Lock()

    @property
    def is_open(self) -> bool:
        return self._port is not None

    def open(self) -> None:
        """Open now; raises :class:`DeviceNotFoundError` if that fails (first open must work)."""
        self._port = open_serial(self.url, self.baudrate, self.timeout, dsrdtr_off=self.dsrdtr_off)
        self._backoff = self.backoff_initial

    def close(self) -> None:
        port, self._port = self._port, None
        if port is not None:
            try:
                port.close()
            except (serial.SerialException, OSError) as err:  # closing a vanished device
                logger.debug("closing %s failed: %s", self.url, err)

    def _lost(self, err: Exception) -> None:
        logger.warning("serial port %s lost (%s); reopening with backoff", self.url, err)
        self.failures += 1
        self.close()
        self._next_try = self.clock.now() + self._backoff

    def _try_reopen(self) -> bool:
        if self._port is not None:
            return True
        if self.clock.now() < self._next_try:
            return False
        try:
            self._port = open_serial(self.url, self.baudrate, self.timeout, dsrdtr_off=self.dsrdtr_off)
        except DeviceNotFoundError as err:
            logger.debug("reopen of %s failed: %s", self.url, err)
            self._next_try = self.clock.now() + self._backoff
            self._backoff = min(self._backoff * 2.0, self.backoff_max)
            return False
        self.reconnects += 1
        self._backoff = self.backoff_initial
        logger.info("serial port %s reopened (reconnect %d)", self.url, self.reconnects)
        return True

    def read(self, size: int = 4096) -> bytes:
        """Up to ``size`` bytes (whatever is waiting, else what arrives within ``timeout``)."""
        if not self._try_reopen():
            time.sleep(min(self.timeout, max(0.0, self._next_try - self.clock.now())))
            return b""
        assert self._port is not None
        try:
            waiting = self._port.in_waiting
            return bytes(self._port.read(max(1, min(size, waiting)) if waiting else 1))
        except (serial.SerialException, OSError, TypeError) as err:
            # TypeError: pyserial's posix read can hit a closed fd during a concurrent close.
            self._lost(err)
            return b""

    def read_waiting(self) -> bytes:
        """Whatever bytes have already arrived, without waiting (``b""`` when none or down)."""
        if self._port is None:
            return b""
        try:
            waiting = self._port.in_waiting
            return bytes(self._port.read(waiting)) if waiting else b""
        except (serial.SerialException, OSError, TypeError) as err:
            self._lost(err)
            return b""

    def write(self, data: bytes) -> None:
        with self._lock:
            if not self._try_reopen():
                raise DeviceTimeoutError(f"serial port {self.url} is down; retrying every "
                                         f"{self._backoff:.2f} s. Check the cable.")
            assert self._port is not None
            try:
                self._port.write(data)
                self._port.flush()
            except (serial.SerialException, OSError) as err:
                self._lost(err)
                raise DeviceTimeoutError(f"writing to {self.url} failed: {err}") from err

    def reset_input(self) -> None:
        """Drop whatever the device sent before now (stale frames, a boot banner)."""
        if self._port is not None:
            try:
                self._port.reset_input_buffer()
            except (serial.SerialException, OSError) as err:
                self._lost(err)


class LinePort:
    """Text lines over a :class:`ReconnectingPort` (Zaber ASCII, GRBL): write a line, read lines
    until a deadline. Accepts CR, LF or CRLF endings; returns lines without them.

    >>> lines = LinePort(ReconnectingPort("loop://", 115200, timeout=0.01))
    >>> lines.port.open(); lines.write_line("ok")
    >>> lines.read_line(timeout=0.5)
    'ok'
    """

    def __init__(self, port: ReconnectingPort, encoding: str = "ascii") -> None:
        self.port = port
        self.encoding = encoding
        self._buffer = bytearray()

    def write_line(self, text: str, newline: str = "\n") -> None:
        self.port.write((text + newline).encode(self.encoding))

    def write_bytes(self, data: bytes) -> None:
        self.port.write(data)

    def clear(self) -> None:
        """Drop buffered input."""
        self._buffer.clear()
        self.port.reset_input()

    def read_line(self, timeout: float) -> str | None:
        """The next non-empty line, or None if none completes within ``timeout`` s (``<= 0``: only
        from bytes that have already arrived, without waiting)."""
        if timeout <= 0:
            self._buffer += self.port.read_waiting()
            return self._pop_line()
        deadline = self.port.clock.now() + timeout
        while True:
            line = self._pop_line()
            if line is not None:
                return line
            if self.port.clock.now() > deadline:
                return None
            self._buffer += self.port.read(4096)

    def _pop_line(self) -> str | None:
        while True:
            ends = [i for i in (self._buffer.find(b"\n"), self._buffer.find(b"\r")) if i >= 0]
            if not ends:
                return None
            cut = min(ends)
            raw = bytes(self._buffer[:cut])
            del self._buffer[: cut + 1]
            text = raw.decode(self.encoding, errors="replace").strip()
            if text:
                return text
