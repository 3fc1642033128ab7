"""MuJoCo's passive viewer (``mujoco.viewer.launch_passive``) on a simulated rig's world.

The window shows the world the rig steps and follows it at every :meth:`MujocoViewer.sync`;
the rig's own loop keeps running the physics. Where there is no display (a server, CI) the
viewer says so in one line and the command carries on headless.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from handsdk.rig import Rig

__all__ = ["MujocoViewer", "display_available", "world_of"]


def display_available() -> bool:
    """Whether a window can open: an X or Wayland display on Linux; macOS and Windows have one."""
    if sys.platform.startswith("linux"):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


def world_of(rig: Rig) -> Any | None:
    """The MuJoCo world (an object with ``model`` and ``data``: the Allegro world, TWENDY-ONE's)
    a rig's simulated devices share, or None for a rig with none."""
    import mujoco

    for candidate in (rig.resources.timebase, *rig.resources.shared.values()):
        if isinstance(getattr(candidate, "model", None), mujoco.MjModel) and isinstance(
                getattr(candidate, "data", None), mujoco.MjData):
            return candidate
    return None


class MujocoViewer:
    """A passive viewer window over the world of the rig last shown (a new rig, a new window)."""

    def __init__(self, say: Callable[[str], None]) -> None:
        self.say = say
        self._handle: Any = None
        self._world: Any = None
        self._told = False

    def show(self, rig: Rig) -> bool:
        """Open the window on ``rig``'s world; False (said once) without a display or a world."""
        world = world_of(rig)
        if world is None or not display_available():
            if not self._told:
                self.say("handsdk: no display (DISPLAY is unset): no MuJoCo viewer, running headless"
                         if world is not None else "handsdk: this rig has no MuJoCo world: no MuJoCo viewer")
                self._told = True
            return False
        if world is not self._world:
            import mujoco.viewer

            self.close()
            self._handle = mujoco.viewer.launch_passive(world.model, world.data)
            self._world = world
        return True

    def sync(self) -> None:
        """Draw the world's current state (nothing once the window was closed)."""
        if self._handle is not None and self._handle.is_running():
            self._handle.sync()

    def close(self) -> None:
        if self._handle is not None:
            self._handle.close()
        self._handle = self._world = None
