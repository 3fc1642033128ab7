"""Gravity torques of the Allegro hand for a given palm orientation, from the MuJoCo model.

BHand's GRAVITY_COMP mode (reference/allegro.md §2.4) feeds the link weights forward; we do the
same with the hand's own model (:func:`handsdk.hands.allegro_model.build_hand`), built once
into a ``mujoco.MjSpec`` with the palm at the configured orientation, and ``mujoco.mj_rne`` at zero
velocity and acceleration. Output in normalised duty via ``DUTY_TO_NEWTON_METRE`` (§1.5 note in
:mod:`handsdk.hands.allegro`). Imports mujoco and the hand's facts only, nothing of the simulation.

>>> model = GravityModel()
>>> model.duty(np.zeros(16)).shape
(16,)
"""

from __future__ import annotations

import mujoco
import numpy as np

from handsdk.hands import allegro
from handsdk.hands.allegro_model import build_hand
from handsdk.interfaces.samples import FloatArray


class GravityModel:
    """Joint torques that hold the links against gravity.

    Args:
        palm_quat: palm orientation in the world (w, x, y, z); gravity is world -z, 9.81 m/s^2.
    """

    def __init__(self, palm_quat: tuple[float, float, float, float] = (
            0.7071067811865476, 0.0, 0.7071067811865475, 0.0)) -> None:
        spec = mujoco.MjSpec()
        spec.compiler.degree = False
        names = build_hand(spec, spec.worldbody, (0.0, 0.0, 0.0), palm_quat, drive="torque")
        self._model = spec.compile()
        self._data = mujoco.MjData(self._model)
        self._qpos_index = np.array([self._model.joint(n).qposadr[0] for n in names.joints])
        self._dof_index = np.array([self._model.joint(n).dofadr[0] for n in names.joints])
        self._result = np.zeros(self._model.nv)

    def newton_metres(self, positions: FloatArray) -> FloatArray:
        """(16,) N*m at joint positions (16,) rad, CAN order."""
        self._data.qpos[self._qpos_index] = positions
        self._data.qvel[:] = 0.0
        mujoco.mj_kinematics(self._model, self._data)
        mujoco.mj_comPos(self._model, self._data)
        mujoco.mj_rne(self._model, self._data, 0, self._result)
        return np.array(self._result[self._dof_index])

    def duty(self, positions: FloatArray) -> FloatArray:
        """(16,) normalised duty at joint positions (16,) rad."""
        return self.newton_metres(positions) / allegro.DUTY_TO_NEWTON_METRE
