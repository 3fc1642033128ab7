"""Pinch postures of the TWENDY-ONE index and thumb, solved on the model's kinematics.

Seed 000's motion (Fig. 3) moves the object from the bottom of the index fingertip to its side:
the fingertips start on a vertical line (index above, thumb below) and end on a horizontal one.
A posture is stated as a pinch (where on the index pad the object touches, the direction from
the thumb's contact to the index's, the object's centre and diameter) and solved for the seven
motors seed 000 controlled (damped Gauss-Newton on finite differences of the forward
kinematics, inside the motor limits, springs relaxed).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import numpy.typing as npt

from handsdk.hands import twendy_one as t1
from handsdk.interfaces.errors import ConfigurationError
from handsdk.sim.entities.twendy_one import pad_geometry
from handsdk.sim.twendy_world import TwendyWorld

SOLVED = t1.ACTIVE_MOTORS
NORMAL_WEIGHT = 0.01  # m per unit of normal error: 1 rad of misalignment weighs as 10 mm
CENTRE_WEIGHT = 0.1  # the object's centre may move from where it was asked for, at a tenth the weight


@dataclass(frozen=True)
class Pinch:
    """``axis``: world direction from the thumb's contact to the index's; ``index_angle``: rad
    around the index pad where it touches (0 = palmar bottom, +pi/2 its side towards +y);
    ``squeeze``: m the fingers close past touching, shared between them."""

    centre: tuple[float, float, float]
    diameter: float
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    index_angle: float = 0.0
    squeeze: float = 0.002


def _pad_point(world: TwendyWorld, data: mujoco.MjData, finger: str, angle: float) -> tuple[np.ndarray, np.ndarray]:
    p = world.params
    centre, semi = pad_geometry(p.fingertip_length(finger), p.link_radius(finger, "distal"))
    local = centre + semi * np.array([np.cos(angle), np.sin(angle), 0.0])
    body = world.model.body(f"{finger}_fingertip").id
    rot = data.xmat[body].reshape(3, 3)
    return data.xpos[body] + rot @ local, rot @ np.array([np.cos(angle), np.sin(angle), 0.0])


def _residual(world: TwendyWorld, data: mujoco.MjData, motors: np.ndarray, goal: Pinch,
              c: np.ndarray) -> np.ndarray:
    data.qpos[world._motor_q] = motors
    data.qpos[world._spring_q] = 0.0
    for finger in t1.COUPLED_FINGERS:
        pip = motors[t1.MOTOR_NAMES.index(f"{finger}_pip")]
        data.qpos[world.model.jnt_qposadr[world.model.joint(f"{finger}_dip_drive").id]] = \
            world.params["dip_pip_ratio"] * pip
    mujoco.mj_kinematics(world.model, data)
    axis = np.asarray(goal.axis, dtype=float) / np.linalg.norm(goal.axis)
    reach = goal.diameter / 2 - goal.squeeze / 2
    pi, ni = _pad_point(world, data, "index", goal.index_angle)
    pt, nt = _pad_point(world, data, "thumb", 0.0)
    return np.concatenate([pi - (c + reach * axis), pt - (c - reach * axis),
                           NORMAL_WEIGHT * (ni + axis), NORMAL_WEIGHT * (nt - axis),
                           CENTRE_WEIGHT * (c - np.asarray(goal.centre))])


def solve_pinch(world: TwendyWorld, goal: Pinch, start: npt.ArrayLike | None = None,
                iterations: int = 200, tolerance: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """The 13 motor angles (rad) of a pinch, and the object centre (m, world) it holds, which
    may differ a little from ``goal.centre``; the parked fingers keep ``start``'s.

    Raises:
        ConfigurationError: no posture within the limits comes within ``tolerance`` (m, the
            largest residual) of the pinch.
    """
    data = mujoco.MjData(world.model)
    q = np.array(t1.HOME if start is None else start, dtype=float)
    lower, upper = world.hand_spec.lower, world.hand_spec.upper
    idx = list(SOLVED)
    n = len(idx)
    c = np.asarray(goal.centre, dtype=float).copy()
    damping = 1e-4
    r = _residual(world, data, q, goal, c)
    for _ in range(iterations):
        jac = np.empty((r.size, n + 3))
        for k in range(n + 3):
            dq, dc = q.copy(), c.copy()
            if k < n:
                dq[idx[k]] += 1e-6
            else:
                dc[k - n] += 1e-6
            jac[:, k] = (_residual(world, data, dq, goal, dc) - r) / 1e-6
        step = np.linalg.solve(jac.T @ jac + damping * np.eye(n + 3), -jac.T @ r)
        trial, tc = q.copy(), c + step[n:]
        trial[idx] = np.clip(q[idx] + step[:n], lower[idx], upper[idx])
        rt = _residual(world, data, trial, goal, tc)
        if rt @ rt < r @ r:
            q, c, r, damping = trial, tc, rt, max(damping / 3, 1e-8)
        else:
            damping *= 10
            if damping > 1e4:
                break
    r = r[:-3]
    if np.max(np.abs(r)) > tolerance:
        raise ConfigurationError(f"no TWENDY-ONE posture reaches the pinch {goal} within the limits "
                                 f"(largest residual {np.max(np.abs(r)) * 1e3:.1f} mm)")
    return q, c
