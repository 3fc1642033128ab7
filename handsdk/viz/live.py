"""A live view of the rigs a command runs: MuJoCo's viewer, a rerun recording, or both.

:meth:`LiveView.watch` takes a rig (each trial's, for an evaluation) and follows every tick of
it, the grasp's included: it wraps the rig's timebase, so that after each ``rig.tick()`` the
viewer redraws and the rerun log reads the devices through their interfaces. Any backend can be
logged; only simulated rigs have a MuJoCo world to show.

>>> LiveView().active
False
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Self

from handsdk.viz.viewer import MujocoViewer

if TYPE_CHECKING:
    from handsdk.backends import Timebase
    from handsdk.rig import Rig
    from handsdk.viz.rerun_log import RerunLog

__all__ = ["LiveView", "WatchedTimebase"]


def _stderr(line: str) -> None:
    print(line, file=sys.stderr)


class WatchedTimebase:
    """A rig's timebase that calls ``after`` once each tick is done (same time, same ticks)."""

    def __init__(self, inner: Timebase, after: Callable[[], None]) -> None:
        self.inner, self.after = inner, after

    def now(self) -> float:
        return self.inner.now()

    def tick(self, period: float) -> None:
        self.inner.tick(period)
        self.after()


class LiveView:
    """MuJoCo's viewer (``viewer``) and/or a rerun log (``rerun_save``: a ``.rrd`` file;
    ``rerun_spawn``: a rerun viewer it starts) on every rig it watches."""

    def __init__(self, viewer: bool = False, rerun_save: Path | None = None, rerun_spawn: bool = False,
                 say: Callable[[str], None] = _stderr) -> None:
        self.viewer = MujocoViewer(say) if viewer else None
        self.log: RerunLog | None = None
        if rerun_save is not None or rerun_spawn:
            from handsdk.viz.rerun_log import RerunLog

            self.log = RerunLog(save=rerun_save, spawn=rerun_save is None)
        self.rigs = 0

    @property
    def active(self) -> bool:
        return self.viewer is not None or self.log is not None

    def watch(self, rig: Rig) -> None:
        """Follow ``rig`` from now on, every tick, until it closes."""
        if not self.active:
            return
        self.rigs += 1
        shown = self.viewer is not None and self.viewer.show(rig)
        log = self.log

        def after_tick() -> None:
            if shown and self.viewer is not None:
                self.viewer.sync()
            if log is not None:
                log.rig(rig)

        rig.timebase = WatchedTimebase(rig.timebase, after_tick)
        after_tick()  # the state before the first tick

    def close(self) -> None:
        if self.viewer is not None:
            self.viewer.close()
        if self.log is not None:
            self.log.close()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
