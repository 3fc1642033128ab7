"""``SharedReader``: one reader thread for one link (a serial port, a websocket), shared by the
devices read through it.

Reference-counted: :meth:`acquire` starts the thread on first use, :meth:`release` stops it on
last. A reader whose thread dies anyway (a bug, an exception nobody foresaw) records why in
``failure`` and wakes every waiter, so its devices raise a fault instead of serving their last
sample forever. Subclasses implement :meth:`_read_until_stopped` and the start/stop hooks.

Imports nothing from handsdk.
"""

from __future__ import annotations

import logging
import threading
from abc import ABC, abstractmethod

logger = logging.getLogger(__name__)


class SharedReader(ABC):
    """Args:
        name: the thread's name and the link in messages (``uskin-reader /dev/ttyUSB0``).
    """

    def __init__(self, name: str) -> None:
        self.name = name
        self.failure: str | None = None
        self._new = threading.Condition()  # notified on every new sample and on a failure
        self._users = 0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def acquire(self) -> None:
        """Start the thread on first use (:meth:`_on_start` first: it may raise, e.g. a port that
        does not open)."""
        if self._users == 0:
            self._on_start()
            with self._new:
                self.failure = None
            self._stop.clear()
            self._thread = threading.Thread(target=self._run, name=self.name, daemon=True)
            self._thread.start()
        self._users += 1

    def release(self) -> None:
        """Stop the thread when the last user leaves."""
        self._users = max(0, self._users - 1)
        if self._users == 0 and self._thread is not None:
            self._stop.set()
            self._thread.join(timeout=3.0)
            self._thread = None
            self._on_stop()

    def _run(self) -> None:
        try:
            self._read_until_stopped()
        except BaseException as err:  # anything, so that no device serves stale samples silently
            logger.exception("%s died", self.name)
            with self._new:
                self.failure = f"the reader thread {self.name!r} died: {err!r}"
                self._new.notify_all()

    def _on_start(self) -> None:
        """Before the thread starts: forget the last session, open the link."""

    def _on_stop(self) -> None:
        """After the thread stopped: close the link."""

    @abstractmethod
    def _read_until_stopped(self) -> None:
        """Read and publish samples until ``self._stop`` is set (the thread's body)."""
