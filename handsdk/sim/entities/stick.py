"""Seed 003's objects (Fig. 4): the wooden stick it trains on and three to generalise to.

Each is a free body ``object`` (joint ``object_free``) registered in
:data:`~handsdk.sim.entities.registry.OBJECTS`. Its frame is the grasp: the origin is the
point held between the fingertips and x runs along the object's axis there, so placing an
object between two fingertips is placing this frame. :attr:`RollObject.radius` is the section's
radius at the grasp (what the fingertips' gap must fit).

* ``"stick"``: wood, 2.5 mm radius, 125 mm long (seed 003 Sec. 4.1), held at its middle;
* ``"long_stick"``: the same, twice as long (object 2#);
* ``"cable"``: a short cable (object 3#): a chain of short capsules joined by ball joints with
  bending stiffness and damping, held at its middle link;
* ``"hex_key"``: an L-shaped steel key (object 4#): heavier, thicker, unbalanced; held on its
  long arm away from the bend, the short arm at one end. The hexagonal section is modelled as a
  round one of the same size across the flats (a rolled key turns on its edges; ours rolls smoothly).

Densities: wood ~600 kg/m^3, steel 7850 kg/m^3, a PVC-insulated copper cable ~2000 kg/m^3
(handbook values). Sizes of the cable and key are ours (the seed gives only the photographs).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import mujoco

from handsdk.sim.entities.base import ScenePart
from handsdk.sim.entities.registry import OBJECTS

if TYPE_CHECKING:
    from handsdk.sim.config import SimConfig

WOOD_DENSITY = 600.0  # kg/m^3
STEEL_DENSITY = 7850.0
CABLE_DENSITY = 2000.0
STICK_RADIUS = 0.0025  # m, seed 003 Sec. 4.1
STICK_LENGTH = 0.125  # m
ALONG_X = [math.cos(math.pi / 4), 0.0, math.sin(math.pi / 4), 0.0]  # a capsule's z turned onto x
ALONG_Y = [math.cos(math.pi / 4), -math.sin(math.pi / 4), 0.0, 0.0]
OBJECT_FRICTION = (0.8, 0.005, 0.0001)
OBJECT_RGBA = {"wood": [0.8, 0.6, 0.3, 1.0], "steel": [0.35, 0.35, 0.4, 1.0], "cable": [0.1, 0.1, 0.1, 1.0]}


def _capsule(body: mujoco.MjsBody, name: str, radius: float, length: float, density: float,
             pos: list[float], quat: list[float], rgba: list[float]) -> None:
    """A capsule whose cylinder is ``length`` long, centred at ``pos``."""
    body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[radius, length / 2, 0.0], pos=pos,
                  quat=quat, density=density, condim=4, friction=list(OBJECT_FRICTION), rgba=rgba)


class RollObject(ScenePart):
    """A graspable object of seed 003: its grasp radius and its total mass (kg)."""

    name: str = "object"
    radius: float = STICK_RADIUS

    def _body(self, spec: mujoco.MjSpec) -> mujoco.MjsBody:
        body = spec.worldbody.add_body(name="object", pos=[0.0, 0.0, 0.3])
        body.add_freejoint(name="object_free")
        return body


@OBJECTS.register("stick")
class Stick(RollObject):
    """A wooden stick held at its middle (object 1# at ``scale`` 1, object 2# at 2)."""

    def __init__(self, config: SimConfig | None = None, scale: float = 1.0) -> None:
        self.length = STICK_LENGTH * scale

    @property
    def mass(self) -> float:
        r = self.radius
        return WOOD_DENSITY * (math.pi * r * r * (self.length - 2 * r) + 4 / 3 * math.pi * r**3)

    def build(self, spec: mujoco.MjSpec) -> None:
        _capsule(self._body(spec), "object", self.radius, self.length - 2 * self.radius, WOOD_DENSITY,
                 [0.0, 0.0, 0.0], ALONG_X, OBJECT_RGBA["wood"])


@OBJECTS.register("long_stick")
def long_stick(config: SimConfig | None = None) -> Stick:
    return Stick(config, scale=2.0)


CABLE_LINKS = 8
CABLE_LINK = 0.010  # m, each link's length (an 80 mm cable)
CABLE_STIFFNESS = 0.002  # N*m/rad per joint: a soft cable sags visibly under its own weight
CABLE_DAMPING = 0.0002  # N*m*s/rad


@OBJECTS.register("cable")
class Cable(RollObject):
    """A short cable: the middle link held, half the links out each way along x."""

    def __init__(self, config: SimConfig | None = None) -> None:
        pass

    @property
    def mass(self) -> float:
        return CABLE_DENSITY * math.pi * self.radius**2 * CABLE_LINK * CABLE_LINKS

    def build(self, spec: mujoco.MjSpec) -> None:
        root = self._body(spec)
        rgba = OBJECT_RGBA["cable"]
        # links are cylinders (no overlap between neighbours) with the middle one a capsule
        _capsule(root, "object", self.radius, CABLE_LINK - 2 * self.radius, CABLE_DENSITY, [0.0, 0.0, 0.0],
                 ALONG_X, rgba)
        for side in (1.0, -1.0):
            parent = root
            for k in range(1, CABLE_LINKS // 2 + (1 if side > 0 else 0)):
                offset = CABLE_LINK / 2 if k == 1 else CABLE_LINK
                link = parent.add_body(name=f"cable_{'p' if side > 0 else 'n'}{k}", pos=[side * offset, 0.0, 0.0])
                link.add_joint(name=f"cable_{'p' if side > 0 else 'n'}{k}_bend", type=mujoco.mjtJoint.mjJNT_BALL,
                               stiffness=CABLE_STIFFNESS, damping=CABLE_DAMPING)
                link.add_geom(name=f"cable_{'p' if side > 0 else 'n'}{k}_geom", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                              size=[self.radius, CABLE_LINK / 2 * 0.98, 0.0], pos=[side * CABLE_LINK / 2, 0.0, 0.0],
                              quat=ALONG_X, density=CABLE_DENSITY, condim=4, friction=list(OBJECT_FRICTION),
                              rgba=rgba)
                parent = link


HEX_RADIUS = 0.0025  # m, half of a 5 mm key across the flats
HEX_LONG = 0.070  # m, the long arm
HEX_SHORT = 0.025  # m, the short arm
HEX_GRIP = 0.020  # m, from the long arm's free end to where it is held


@OBJECTS.register("hex_key")
class HexKey(RollObject):
    """An L-shaped steel key held on its long arm ``HEX_GRIP`` from the free end."""

    radius = HEX_RADIUS

    def __init__(self, config: SimConfig | None = None) -> None:
        pass

    @property
    def mass(self) -> float:
        r = self.radius  # two capsules: their cylinders and a ball's worth of caps each
        return STEEL_DENSITY * math.pi * (r * r * (HEX_LONG + HEX_SHORT) + 2 * 4 / 3 * r**3)

    def build(self, spec: mujoco.MjSpec) -> None:
        body = self._body(spec)
        rgba = OBJECT_RGBA["steel"]
        centre = HEX_LONG / 2 - HEX_GRIP  # the long arm's centre, from the grasp along +x
        _capsule(body, "object", self.radius, HEX_LONG, STEEL_DENSITY, [centre, 0.0, 0.0], ALONG_X, rgba)
        _capsule(body, "hex_key_short", self.radius, HEX_SHORT, STEEL_DENSITY,
                 [HEX_LONG - HEX_GRIP, HEX_SHORT / 2, 0.0], ALONG_Y, rgba)
