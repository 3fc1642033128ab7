"""Progress of long work: a tqdm bar on a terminal, plain lines in a log file, nothing when quiet.

A bar drawn into a file is a wall of carriage returns, so off a terminal ``handsdk train`` and
``handsdk eval`` used to show nothing at all for half an hour. :func:`progress` gives both the same
``update`` / ``set_postfix`` / ``close`` calls; off a terminal it writes a line at most every
``interval_s`` seconds, and always the last one.

>>> import io
>>> lines = io.StringIO()
>>> bar = progress(2, "train", "epoch", stream=lines, interval_s=0)
>>> bar.update(); bar.set_postfix(val="0.1"); bar.update(); bar.close()
>>> [line.rsplit(", ", 1)[0] for line in lines.getvalue().splitlines()]  # each ends with the seconds
['train: 1/2 epoch', 'train: 2/2 epoch, val 0.1']
"""

from __future__ import annotations

import sys
import time
from typing import Any, Protocol, TextIO

from tqdm import tqdm

__all__ = ["Progress", "progress"]


class Progress(Protocol):
    """What the long loops call; tqdm and :class:`_Lines` both have it."""

    def update(self, n: int = 1) -> Any: ...

    def set_postfix(self, **values: Any) -> Any: ...

    def close(self) -> Any: ...


class _Lines:
    """tqdm's calls as a line ``desc: n/total unit, key value, ..., elapsed`` per ``interval_s``."""

    def __init__(self, total: int, desc: str, unit: str, stream: TextIO, interval_s: float) -> None:
        self.total, self.desc, self.unit, self.stream, self.interval_s = total, desc, unit, stream, interval_s
        self.n, self.shown, self.postfix = 0, 0, ""
        self.start = self.last = time.perf_counter()

    def update(self, n: int = 1) -> None:
        self.n += n
        now = time.perf_counter()
        if now - self.last >= self.interval_s or self.n >= self.total:
            self._line(now)

    def set_postfix(self, **values: Any) -> None:
        self.postfix = "".join(f", {key} {value}" for key, value in values.items())

    def close(self) -> None:
        if self.n != self.shown:
            self._line(time.perf_counter())

    def _line(self, now: float) -> None:
        print(f"{self.desc}: {self.n}/{self.total} {self.unit}{self.postfix}, {now - self.start:.0f} s",
              file=self.stream, flush=True)
        self.shown, self.last = self.n, now


def progress(
    total: int, desc: str, unit: str, *, quiet: bool = False, stream: TextIO | None = None,
    interval_s: float = 30.0,
) -> Progress:
    """A bar on a terminal, a line per ``interval_s`` elsewhere, nothing when ``quiet``.

    Args:
        total: steps the work takes (epochs, episodes, trials).
        desc: what is running, the line's first word.
        unit: what a step is.
        quiet: show nothing.
        stream: where to write (default: stderr).
        interval_s: off a terminal, the least time between two lines.
    """
    out = sys.stderr if stream is None else stream
    if quiet or out.isatty():
        bar: Progress = tqdm(total=total, desc=desc, unit=unit, file=out, disable=quiet)
        return bar
    return _Lines(total, desc, unit, out, interval_s)
