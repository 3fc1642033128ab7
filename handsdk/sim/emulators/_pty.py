"""A pseudo-terminal that plays a USB-serial device, unplug and replug included.

The device side (the emulator) holds the pty's master; the host side (the driver) opens
:attr:`PtyDevice.path`, a symlink in a private temporary folder that points to the current slave
(``/dev/pts/N``). :meth:`unplug` closes the pty, so the driver's next read fails the way a pulled
cable does (EIO); :meth:`replug` makes a new pty and points the same path at it, as udev keeps a
``/dev/serial/by-id`` name across a replug.

:meth:`host_opened` tells when the host (re)opened the port: pyserial sets the line's speed on every
open, and the device end resets it to a sentinel each time it looks. An emulator of a board that
resets on open (an Arduino's DTR) reboots then; a pty has no DTR line to watch.

Writes never block: when the host does not read, bytes are dropped (and counted), like a USB device
whose host stopped polling. Linux and macOS only (``os.openpty``).

This module imports nothing from handsdk.
"""

from __future__ import annotations

import errno
import os
import select
import shutil
import tempfile
import termios
import tty

# A line speed no host asks for: when the slave's speed is not this, a host has configured it.
_SENTINEL_SPEED = termios.B50


class PtyDevice:
    """The device end of a pseudo-terminal.

    >>> dev = PtyDevice("demo")
    >>> dev.path.endswith("demo")
    True
    >>> dev.close()
    """

    def __init__(self, name: str = "ttyEMU0") -> None:
        self._dir = tempfile.mkdtemp(prefix="handsdk-pty-")
        self.path = os.path.join(self._dir, name)
        self.dropped_bytes = 0
        self._master: int | None = None
        self._slave: int | None = None
        self.replug()

    @property
    def is_plugged(self) -> bool:
        return self._master is not None

    def replug(self) -> None:
        """(Re)create the pty and point :attr:`path` at it."""
        self.unplug()
        master, slave = os.openpty()
        tty.setraw(slave)  # no echo, no line editing: bytes pass unchanged both ways
        attrs = termios.tcgetattr(slave)
        attrs[3] &= ~termios.ECHO
        attrs[4] = attrs[5] = _SENTINEL_SPEED
        termios.tcsetattr(slave, termios.TCSANOW, attrs)
        os.set_blocking(master, False)
        self._master, self._slave = master, slave
        tmp = self.path + ".new"
        os.symlink(os.ttyname(slave), tmp)
        os.replace(tmp, self.path)

    def host_opened(self) -> bool:
        """True once after each time the host opened (configured) the port."""
        slave = self._slave
        if slave is None:
            return False
        try:
            attrs = termios.tcgetattr(slave)
            if attrs[4] == _SENTINEL_SPEED:
                return False
            attrs[4] = attrs[5] = _SENTINEL_SPEED
            termios.tcsetattr(slave, termios.TCSANOW, attrs)
        except termios.error:
            return False
        return True

    def unplug(self) -> None:
        """Close the pty: the host's reads fail until :meth:`replug`."""
        master, slave = self._master, self._slave
        self._master = self._slave = None
        if os.path.lexists(self.path):
            os.unlink(self.path)
        for fd in (master, slave):
            if fd is not None:
                os.close(fd)

    def close(self) -> None:
        self.unplug()
        shutil.rmtree(self._dir, ignore_errors=True)

    def write(self, data: bytes) -> int:
        """Send bytes to the host; returns how many went out (the rest is dropped)."""
        if self._master is None:
            self.dropped_bytes += len(data)
            return 0
        try:
            sent = os.write(self._master, data)
        except BlockingIOError:
            sent = 0
        except OSError as err:
            if err.errno not in (errno.EIO, errno.EBADF):
                raise
            sent = 0
        self.dropped_bytes += len(data) - sent
        return sent

    def read(self, timeout: float) -> bytes:
        """Bytes the host wrote, waiting up to ``timeout`` s; ``b""`` when none (or unplugged)."""
        master = self._master
        if master is None:
            return b""
        try:
            ready, _, _ = select.select([master], [], [], timeout)
            if not ready:
                return b""
            return os.read(master, 4096)
        except (BlockingIOError, ValueError):
            return b""
        except OSError as err:
            if err.errno in (errno.EIO, errno.EBADF):
                return b""
            raise
