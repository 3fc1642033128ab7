"""Grasped objects: spheres, cylinders, eggs and cubes of 20-60 mm in light foam.

Seed 001 Fig. 5 and Table IV: Styrofoam sphere and cylinder of 40 mm (and 50, 60 mm for
generalisation), daily objects of 4-11 g. The object is a free body ``object`` (joint
``object_free``); its geom is ``object``.
"""

from __future__ import annotations

import mujoco

from handsdk.sim.config import ObjectConfig
from handsdk.sim.entities.base import ScenePart

OBJECT_SOLREF = (0.01, 1.0)


class GraspedObject(ScenePart):
    """The object, at ``pos`` (m, world) until a reset places it."""

    def __init__(self, config: ObjectConfig, pos: tuple[float, float, float]) -> None:
        self.config = config
        self.pos = pos

    def build(self, spec: mujoco.MjSpec) -> None:
        cfg = self.config
        body = spec.worldbody.add_body(name="object", pos=list(self.pos))
        body.add_freejoint(name="object_free")
        r = cfg.size / 2
        shapes = {
            "sphere": (mujoco.mjtGeom.mjGEOM_SPHERE, [r, 0, 0]),
            # Cylinder axis along the world x, the axis the twist rolls the object about (seed 001
            # Fig. 5 b-1: rolled from the tip to the side of the fingertip). A cylinder lying across
            # it (along y) cannot roll that way: the centred twist dropped it.
            "cylinder": (mujoco.mjtGeom.mjGEOM_CYLINDER, [r, r * 1.5, 0]),
            "egg": (mujoco.mjtGeom.mjGEOM_ELLIPSOID, [r, r, r * 1.3]),
            "cube": (mujoco.mjtGeom.mjGEOM_BOX, [r, r, r]),
        }
        gtype, size = shapes[cfg.shape]
        quat = [0.7071068, 0, 0.7071068, 0] if cfg.shape == "cylinder" else [1, 0, 0, 0]  # z -> x
        body.add_geom(name="object", type=gtype, size=size, quat=quat, mass=cfg.mass, condim=4,
                      friction=[cfg.friction, 0.005, 0.0001], solref=list(OBJECT_SOLREF),
                      rgba=[0.95, 0.55, 0.2, 1.0])
