"""The XYZ positioning stage (seed 002 Fig. 5): a holder that carries the object to a commanded
offset from the fingertip centres, holds it while the fingers close, then lets go.

The holder is a mocap body; holding is a weld equality between holder and object, switched off
on release (the real stage lowers its holder away; a weld is how the sim lets the object go
without dragging it). The holder's small pin is visual only.
"""

from __future__ import annotations

import mujoco

from handsdk.sim.entities.base import ScenePart

STAGE_WELD = "stage_hold"
STAGE_HOLDER = "stage_holder"


class Stage(ScenePart):
    """The holder at ``pos`` (m, world), welded to the body ``holds`` (built before it)."""

    def __init__(self, pos: tuple[float, float, float], holds: str = "object") -> None:
        self.pos = pos
        self.holds = holds

    def build(self, spec: mujoco.MjSpec) -> None:
        holder = spec.worldbody.add_body(name=STAGE_HOLDER, pos=list(self.pos), mocap=True)
        holder.add_geom(name="stage_pin", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.002, 0.02, 0],
                        pos=[0, 0, -0.042], contype=0, conaffinity=0, rgba=[0.5, 0.5, 0.55, 0.6])
        weld = spec.add_equality(name=STAGE_WELD, type=mujoco.mjtEq.mjEQ_WELD, name1=STAGE_HOLDER,
                                 name2=self.holds, objtype=mujoco.mjtObj.mjOBJ_BODY)
        # anchor (3), relative position (3), relative quaternion (4), torque scale: the object
        # sits at the holder's origin, unrotated. (Set explicitly: MjSpec's defaults are not XML's.)
        weld.data[:11] = [0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1]
        weld.solref = [0.005, 1.0]
