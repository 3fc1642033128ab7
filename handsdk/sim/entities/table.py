"""The room: the floor an object falls to, two lights and the side camera of the filmstrips."""

from __future__ import annotations

import mujoco

from handsdk.sim.entities.base import ScenePart


class Table(ScenePart):
    """Static: a floor plane at z = 0 (geom ``floor``), lights ``key`` and ``fill``, camera ``side``."""

    def build(self, spec: mujoco.MjSpec) -> None:
        world = spec.worldbody
        world.add_light(name="key", pos=[0.1, -0.3, 0.8], dir=[-0.1, 0.4, -1.0])
        world.add_light(name="fill", pos=[0.5, 0.4, 0.4], dir=[-1.0, -0.6, -0.5], diffuse=[0.4, 0.4, 0.4])
        world.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.5, 0.5, 0.01],
                       rgba=[0.85, 0.87, 0.9, 1.0])
        world.add_camera(name="side", pos=[0.10, -0.32, 0.27], xyaxes=[1, 0, 0, 0, 0.2, 1])
