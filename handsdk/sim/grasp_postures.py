"""Solve for pinch postures: joint angles that put given points of the index and thumb pads on
opposite sides of an object.

Posture interpolation control needs a start and a goal posture per task and object (seed 001
Sec. IV-A: "the start and end joint angles have to be defined for each object"). Instead of
hand-tuning joint angles, we state where each fingertip should touch the object (a height along
the pad and an angle around it, :func:`handsdk.sim.entities.fingertip.pad_point`) and in which
direction the index pad should face, and solve the kinematics (damped Gauss-Newton on the
forward kinematics of the MuJoCo model, within the joint limits). The demonstrator of the
learned skills uses the same solver with the true object position to adapt its postures.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import numpy.typing as npt

from handsdk.hands import allegro
from handsdk.interfaces.errors import ConfigurationError
from handsdk.sim.entities.fingertip import pad_point

SOLVED_JOINTS = allegro.INDEX + allegro.THUMB


@dataclass(frozen=True)
class PadContact:
    """Where on a pad the object should touch: ``height`` m along the pad from its centre
    (positive towards the tip), ``angle`` rad around it (0 = palmar, positive towards +y)."""

    height: float = 0.0
    angle: float = 0.0


@dataclass(frozen=True)
class PinchGoal:
    """A pinch: both pad contacts, the object's radius, how much the fingers squeeze past touching
    (m, shared between the two), the world direction the index pad normal should face (or None),
    and where the object centre should be (world, or None)."""

    index: PadContact
    thumb: PadContact
    radius: float
    squeeze: float = 0.002
    index_normal: tuple[float, float, float] | None = None
    centre: tuple[float, float, float] | None = None


class PinchSolver:
    """Kinematics of a compiled world's hand, for posture solving (it never steps physics)."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self._qadr = np.array([model.jnt_qposadr[model.joint(j).id] for j in allegro.JOINT_NAMES])
        self._tip = {f: model.body(f"{f}_fingertip").id for f in ("index", "thumb")}

    def contact_frame(self, q: np.ndarray, finger: str, contact: PadContact) -> tuple[np.ndarray, np.ndarray]:
        """World position and outward normal of a pad point at posture ``q``."""
        self.data.qpos[self._qadr] = q
        mujoco.mj_kinematics(self.model, self.data)
        b = self._tip[finger]
        rot = self.data.xmat[b].reshape(3, 3)
        z = contact.height + 0.012  # pad centre height in the fingertip frame
        p, n = pad_point(z, contact.angle)
        return self.data.xpos[b] + rot @ p, rot @ n

    def residual(self, q: np.ndarray, goal: PinchGoal) -> np.ndarray:
        pi, ni = self.contact_frame(q, "index", goal.index)
        pt, nt = self.contact_frame(q, "thumb", goal.thumb)
        r = goal.radius - goal.squeeze / 2
        ci, ct = pi + r * ni, pt + r * nt
        parts = [(ci - ct) * 100.0, (ni + nt) * 0.5]  # same centre (cm), opposed normals
        if goal.index_normal is not None:
            parts.append((ni - np.asarray(goal.index_normal)) * 0.5)
        if goal.centre is not None:
            parts.append(((ci + ct) / 2 - np.asarray(goal.centre)) * 100.0)
        return np.concatenate(parts)

    def path_residual(self, q_start: np.ndarray, q_goal: np.ndarray, start: PinchGoal,
                      goal: PinchGoal, vias: int = 3) -> np.ndarray:
        """Pinch mismatch along the straight joint-space path from ``q_start`` to ``q_goal``,
        assuming the contacts roll linearly from ``start``'s to ``goal``'s pad points."""
        parts = []
        for a in np.linspace(0, 1, vias + 2)[1:-1]:
            q = q_start + a * (q_goal - q_start)
            via = PinchGoal(
                PadContact(*(np.array([start.index.height, start.index.angle]) * (1 - a)
                             + np.array([goal.index.height, goal.index.angle]) * a)),
                PadContact(*(np.array([start.thumb.height, start.thumb.angle]) * (1 - a)
                             + np.array([goal.thumb.height, goal.thumb.angle]) * a)),
                radius=goal.radius, squeeze=goal.squeeze)
            parts.append(self.residual(q, via)[:3])
        return np.concatenate(parts)

    def object_centre(self, q: np.ndarray, goal: PinchGoal) -> np.ndarray:
        """Where the object centre sits at posture ``q`` (midpoint of the two estimates)."""
        pi, ni = self.contact_frame(q, "index", goal.index)
        pt, nt = self.contact_frame(q, "thumb", goal.thumb)
        r = goal.radius - goal.squeeze / 2
        centre: np.ndarray = (pi + r * ni + pt + r * nt) / 2
        return centre

    def solve(self, goal: PinchGoal, q0: npt.ArrayLike, iterations: int = 200,
              regularise: float = 0.02, path_from: tuple[np.ndarray, PinchGoal] | None = None,
              margin: float = 0.0) -> tuple[np.ndarray, float]:
        """Joint angles (16,) that meet ``goal`` starting from ``q0``; returns (q, residual norm).

        Only index and thumb joints move; ``regularise`` pulls them gently towards ``q0``. With
        ``path_from=(q_start, start_goal)`` the straight path from ``q_start`` must keep the pinch
        too (so posture interpolation between the two rolls the object rather than dropping it). The
        joint limits are kept by solving for ``u`` with ``q = centre + half_range * sin(u)``, so
        the Gauss-Newton steps never stall on a clipped bound; ``margin`` (rad) keeps the solution
        that far inside them.
        """
        q = np.array(q0, dtype=float)
        idx = np.array(SOLVED_JOINTS)
        lower, upper = allegro.LOWER[idx] + margin, allegro.UPPER[idx] - margin
        if np.any(lower >= upper):
            raise ConfigurationError(f"a margin of {margin} rad leaves no range for some joints")
        centre, half = (lower + upper) / 2, (upper - lower) / 2
        u = np.arcsin(np.clip((q[idx] - centre) / half, -0.999, 0.999))
        q_ref = q[idx].copy()

        def residual(u_: np.ndarray) -> np.ndarray:
            q[idx] = centre + half * np.sin(u_)
            parts = [self.residual(q, goal), regularise * (q[idx] - q_ref)]
            if path_from is not None:
                parts.append(self.path_residual(path_from[0], q, path_from[1], goal))
            return np.concatenate(parts)

        damping = 1e-4
        r = residual(u)
        for _ in range(iterations):
            jac = np.empty((r.size, idx.size))
            for k in range(idx.size):
                du = u.copy()
                du[k] += 1e-6
                jac[:, k] = (residual(du) - r) / 1e-6
            step = np.linalg.solve(jac.T @ jac + damping * np.eye(idx.size), -jac.T @ r)
            r_new = residual(u + step)
            if r_new @ r_new < r @ r:
                u, r, damping = u + step, r_new, max(damping / 3, 1e-9)
            else:
                damping *= 10
            if np.linalg.norm(step) < 1e-10 or damping > 1e6:
                break
        q[idx] = centre + half * np.sin(u)
        return q, float(np.linalg.norm(self.residual(q, goal)))
