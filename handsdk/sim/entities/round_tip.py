"""The Allegro's published round fingertip, without sensors: what a parked finger wears.

A sphere of the tip's 12 mm radius (shared/reference/allegro.md §3) with the URDF tip link's
mass; the fingertip module ``"round"`` (:mod:`handsdk.sim.entities.base`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import mujoco

from handsdk.sim.entities.base import FingertipModule, new_spec
from handsdk.sim.entities.fingertip import FINGERTIP_MASS
from handsdk.sim.entities.registry import FINGERTIPS

if TYPE_CHECKING:
    from handsdk.sim.config import SimConfig

TIP_RADIUS = 0.012  # m, ref §3


@FINGERTIPS.register("round")
class RoundFingertip(FingertipModule):
    contact_geoms = ("pad",)

    def __init__(self, config: SimConfig) -> None:
        pass

    def build(self) -> mujoco.MjSpec:
        spec = new_spec()
        tip = spec.worldbody.add_body(name=self.body)
        tip.add_geom(name="pad", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[TIP_RADIUS, 0, 0],
                     pos=[0, 0, TIP_RADIUS], mass=FINGERTIP_MASS, rgba=[0.3, 0.3, 0.3, 1.0])
        return spec
