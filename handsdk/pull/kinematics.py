"""The kinematic model of index and thumb (seed 004 Sec. IV): "a kinematic model uses the motor
joint angles and spring angles to calculate the position and orientation of the force-torque
sensors" — batched over any number of states, in numpy.

The chains (hinges, offsets, axes) are read once from the TWENDY-ONE MuJoCo model, so the model's
numbers (``handsdk.hands.twendy_one.FACTS``) are the only source; poses are then computed the way
MuJoCo composes them (child = parent * offset * rotation about each hinge), for arrays of
states at a time (the planner's 2187 successors, the SVM's perturbed postures).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import mujoco
import numpy as np
import numpy.typing as npt

from handsdk.hands import twendy_one as t1
from handsdk.interfaces.errors import ConfigurationError
from handsdk.regrasp.features import FINGERTIPS, MOTORS
from handsdk.sim.twendy_world import TwendySimConfig, TwendyWorld

Array = npt.NDArray[np.float64]
MOTOR_NAMES = tuple(t1.MOTOR_NAMES[m] for m in MOTORS)  # index mp2 mp1 pip, thumb cm1 cm2 mp ip


def _quat_matrix(q: Array) -> Array:
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


_EYE = np.eye(3)


def _axis_rotations(axis: Array, angles: Array) -> Array:
    """(N, 3, 3) rotations by ``angles`` (N,) about the unit ``axis`` (Rodrigues)."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    s, c = np.sin(angles)[:, None, None], np.cos(angles)[:, None, None]
    return np.asarray(_EYE + s * k + (1 - c) * (k @ k))


@dataclass(frozen=True)
class Link:
    pos: Array  # (3,) offset from the parent body
    rot: Array  # (3, 3) rotation from the parent body
    joints: tuple[tuple[str, Array, Array], ...]  # (joint name, anchor (3,), unit axis (3,)) in this body


@dataclass(frozen=True)
class Chain:
    """The bodies from the world to one fingertip."""

    links: tuple[Link, ...]
    pad_centre: Array  # (3,) in the fingertip frame
    joint_names: tuple[str, ...]

    @classmethod
    def from_model(cls, model: mujoco.MjModel, finger: str) -> Chain:
        body = model.body(f"{finger}_fingertip").id
        ids: list[int] = []
        while body:
            ids.append(body)
            body = int(model.body_parentid[body])
        links = []
        for b in reversed(ids):
            joints = []
            for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b]):
                if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
                    raise ConfigurationError(f"{finger}'s chain has a joint that is not a hinge")
                joints.append((model.joint(j).name, np.array(model.jnt_pos[j]), np.array(model.jnt_axis[j])))
            links.append(Link(np.array(model.body_pos[b]), _quat_matrix(np.array(model.body_quat[b])), tuple(joints)))
        site = model.site(f"{finger}_pad_centre").id
        return cls(tuple(links), np.array(model.site_pos[site]), tuple(n for lk in links for n, _, _ in lk.joints))

    def poses(self, q: dict[str, Array]) -> tuple[Array, Array, dict[str, tuple[Array, Array]]]:
        """Fingertip position (N, 3), rotation (N, 3, 3) and each joint's world (anchor, axis),
        for joint angles ``q`` by name, each (N,)."""
        n = len(next(iter(q.values())))
        pos = np.zeros((n, 3))
        rot = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
        frames: dict[str, tuple[Array, Array]] = {}
        for link in self.links:  # einsum: numpy's matmul is slow on stacks of 3x3
            pos = pos + np.einsum("nij,j->ni", rot, link.pos)
            rot = np.einsum("nij,jk->nik", rot, link.rot)
            for name, anchor, axis in link.joints:
                world_anchor = pos + np.einsum("nij,j->ni", rot, anchor)
                frames[name] = (world_anchor, np.einsum("nij,j->ni", rot, axis))
                rot = np.einsum("nij,njk->nik", rot, _axis_rotations(axis, q[name]))
                pos = world_anchor - np.einsum("nij,j->ni", rot, anchor)
        return pos, rot, frames


class HandKinematics:
    """Fingertip frames, pad centres and joint axes of index and thumb from the 7 motor angles and
    the index's 2 spring displacements (MP1, DIP), batched: every argument (..., 7) and (..., 2)."""

    def __init__(self, model: mujoco.MjModel, dip_pip_ratio: float) -> None:
        self.chains = {f: Chain.from_model(model, f) for f in FINGERTIPS}
        self.ratio = dip_pip_ratio

    def joint_values(self, motors: Array, springs: Array) -> dict[str, Array]:
        m = {name: motors[:, k] for k, name in enumerate(MOTOR_NAMES)}
        return {**m, "index_mp1_spring": -springs[:, 0], "index_dip_drive": self.ratio * m["index_pip"],
                "index_dip_spring": -springs[:, 1]}

    def frames(self, motors: npt.ArrayLike, springs: npt.ArrayLike) -> dict[str, Array]:
        """Keys ``{finger}_pos`` (..., 3), ``{finger}_rot`` (..., 3, 3), ``{finger}_pad`` (..., 3),
        ``mp1_anchor``/``mp1_axis``, ``dip_anchor``/``dip_axis`` (..., 3), all world."""
        mo = np.asarray(motors, dtype=float)
        sp = np.asarray(springs, dtype=float)
        lead = mo.shape[:-1]
        q = self.joint_values(mo.reshape(-1, 7), np.broadcast_to(sp, (*lead, 2)).reshape(-1, 2))
        out: dict[str, Array] = {}
        for finger, chain in self.chains.items():
            pos, rot, joints = chain.poses(q)
            out[f"{finger}_pos"], out[f"{finger}_rot"] = pos, rot
            out[f"{finger}_pad"] = pos + rot @ chain.pad_centre
            if finger == "index":
                for part, joint in (("mp1", "index_mp1_spring"), ("dip", "index_dip_spring")):
                    out[f"{part}_anchor"], out[f"{part}_axis"] = joints[joint]
        return {k: v.reshape(*lead, *v.shape[1:]) for k, v in out.items()}


@cache
def twendy_kinematics() -> HandKinematics:
    """The default TWENDY-ONE model's kinematics (compiled once)."""
    world = TwendyWorld(TwendySimConfig.ideal())
    return HandKinematics(world.model, world.params["dip_pip_ratio"])

