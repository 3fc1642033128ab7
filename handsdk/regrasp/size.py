"""The object's size from the initial grasp, by kinematics (seed 000 Sec. IV-A, V-A).

"The object size was not provided, but when the hand grasps an object, the object size is
calculated using a kinematic model of the hand and the joint angles." Once the grasp settles, the
index and thumb joint angles (motor angles minus spring displacements, Sec. III-A) place both
fingertip pads; the object's diameter is the gap between the pads along the line joining their
centres (pad-centre distance minus both pads' radii). The kinematic model is the TWENDY-ONE
MuJoCo model's kinematics only (no physics). Sizes go into the network as seed 000's Fig. 4 code:
-0.8 at 20 mm, 0 at 40 mm, +0.8 at 60 mm.
"""

from __future__ import annotations

from collections.abc import Mapping

import mujoco
import numpy as np
import numpy.typing as npt

from handsdk.hands import twendy_one as t1
from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.samples import HandState

SIZE_CENTRE = 0.040  # m, code 0 (Fig. 4)
SIZE_PER_CODE = 0.025  # m per unit of code: 20 mm -> -0.8, 60 mm -> +0.8 (Fig. 4)
SHAPE_CODES = {"sphere": -0.8, "cylinder": 0.8}  # seed 000 Sec. IV-A


def size_code(diameter_m: float) -> float:
    return (diameter_m - SIZE_CENTRE) / SIZE_PER_CODE


def shape_code(shape: str) -> float:
    """Seed 000's shape code; shapes it never coded (egg, cube) sit between, at 0."""
    return SHAPE_CODES.get(shape, 0.0)


class GraspSizeEstimator:
    """Object diameter (m) from a settled index-thumb grasp, on the TWENDY-ONE's kinematics."""

    def __init__(self, model: Mapping[str, float] | None = None) -> None:
        from handsdk.sim.twendy_world import TwendySimConfig, build_twendy_spec

        config = TwendySimConfig.ideal(model=dict(model or {}))
        self.params = t1.twendy_parameters(config.model)
        self.model = build_twendy_spec(config).compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._motor_q = np.array([m.jnt_qposadr[m.joint(n).id] for n in t1.MOTOR_NAMES])
        self._spring_q = np.array([m.jnt_qposadr[m.joint(f"{j}_spring").id] for j in t1.SPRING_JOINTS])
        self._dip_q = {f: m.jnt_qposadr[m.joint(f"{f}_dip_drive").id] for f in t1.COUPLED_FINGERS}
        self._tip = {f: m.body(f"{f}_fingertip").id for f in ("index", "thumb")}
        self._pad: dict[str, tuple[np.ndarray, float]] = {}
        for finger in ("index", "thumb"):
            length = self.params.fingertip_length(finger)
            self._pad[finger] = (np.array([0.0, 0.0, length / 2]), self.params.link_radius(finger, "distal"))

    def pad_centres(self, motors: npt.ArrayLike, springs: npt.ArrayLike) -> dict[str, np.ndarray]:
        """World positions (m) of the index and thumb pad centres for these motor angles (13,)
        and spring displacements (6,), rad."""
        q, s = np.asarray(motors, dtype=float), np.asarray(springs, dtype=float)
        self.data.qpos[:] = 0.0
        self.data.qpos[self._motor_q] = q
        self.data.qpos[self._spring_q] = -s  # the spring hinge turns against the displacement
        for finger, adr in self._dip_q.items():
            self.data.qpos[adr] = self.params["dip_pip_ratio"] * q[t1.MOTOR_NAMES.index(f"{finger}_pip")]
        mujoco.mj_kinematics(self.model, self.data)
        out = {}
        for finger, body in self._tip.items():
            local, _ = self._pad[finger]
            out[finger] = self.data.xpos[body] + self.data.xmat[body].reshape(3, 3) @ local
        return out

    def diameter(self, motors: npt.ArrayLike, springs: npt.ArrayLike) -> float:
        """m: the gap between the index and thumb pads."""
        c = self.pad_centres(motors, springs)
        gap = float(np.linalg.norm(c["index"] - c["thumb"])) - self._pad["index"][1] - self._pad["thumb"][1]
        return gap

    def from_state(self, state: HandState) -> float:
        """m, from a hand reading (springs required).

        Raises:
            ConfigurationError: the reading has no spring displacements (not a TWENDY-ONE).
        """
        if state.spring_displacements is None or state.positions.shape != (len(t1.MOTOR_NAMES),):
            raise ConfigurationError("the grasp size needs a TWENDY-ONE reading (13 motors and the springs)")
        return self.diameter(state.positions, state.spring_displacements)
