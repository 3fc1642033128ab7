"""Action space reduction (seed 003 Sec. 3.1, 4.1): a 0.1 rad grid filtered by kinematics.

The index base joint is fixed; each of the other seven joints (index 1-3, thumb 0-3) takes the
values of a 0.1 rad grid over its range. A posture is kept when the index tip's sphere lies in a
box in front of the Digit's gel (the object fits between them, pressed a little, its contact
on the gel) and the index pad faces the gel (its palmar axis within :data:`FACING` of the gel's
inward normal): the seed's box and orientation constraints.

The grid holds billions of postures, but the constraints couple the fingers only through the
pair (thumb gel frame, index tip), so each finger's forward kinematics is computed once over its
own grid (thousands of postures each, with MuJoCo) and the pairs are tested in vectorised
blocks: index tips in each thumb posture's gel frame, never the joint product itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import product

import mujoco
import numpy as np
import numpy.typing as npt

from handsdk.hands import allegro
from handsdk.roll_stick.scene import HAND_JOINTS, MOVING, RollScene, full_posture
from handsdk.sim.entities.round_tip import TIP_RADIUS

FloatArray = npt.NDArray[np.float64]

GRID_STEP = 0.1  # rad, seed 003 Sec. 3.1
# The constraints, adjusted by hand as the seed's were: the Allegro's index reaches the thumb's
# gel at a slant, so a tighter facing angle leaves only a handful of postures.
BOX_X = 0.004  # m, half-width of the box across the gel (its columns)
BOX_Y = 0.006  # m, half-length along the gel (its rows, along the thumb)
SQUEEZE = (0.004, 0.010)  # m: how far the gap is narrower than the object (min, max)
FACING = math.radians(60.0)  # the index pad's palmar axis from the gel's inward normal
BLOCK = 1024  # thumb postures per vectorised block
CELL = 0.01  # m, voxel of the coarse pass (larger than the box)


def joint_grid(joint: int, step: float = GRID_STEP) -> FloatArray:
    """The grid of one joint (CAN index): lower limit, lower + step, ..., up to the upper."""
    return np.arange(allegro.LOWER[joint], allegro.UPPER[joint] + 1e-9, step)


def grid_size(joints: tuple[int, ...] = HAND_JOINTS) -> int:
    """Postures of the grid over ``joints`` (the seed counts all eight: 2,244,806,784 on its hand)."""
    return math.prod(len(joint_grid(j)) for j in joints)


@dataclass(frozen=True)
class FingerKinematics:
    """Forward kinematics of one finger over its own grid: postures and what the filter reads."""

    postures: FloatArray  # (n, n_joints) rad
    origin: FloatArray  # (n, 3) m: the gel centre (thumb) or the tip sphere's centre (index)
    axes: FloatArray  # (n, 3, 3): the gel frame (thumb) or the tip frame (index), columns


def finger_kinematics(scene: RollScene, joints: tuple[int, ...], fixed: dict[int, float]) -> FingerKinematics:
    """Run MuJoCo's kinematics over the grid of ``joints`` with ``fixed`` joints held."""
    grids = [joint_grid(j) for j in joints]
    postures = np.array(list(product(*grids)))
    q = full_posture(np.zeros(len(MOVING)))
    for j, value in fixed.items():
        q[j] = value
    scene.pose_hand(q)
    thumb = joints[0] in allegro.THUMB
    origin = np.empty((len(postures), 3))
    axes = np.empty((len(postures), 3, 3))
    for i, p in enumerate(postures):
        scene.pose_hand(p, joints)
        mujoco.mj_kinematics(scene.model, scene.data)
        if thumb:
            origin[i], axes[i] = scene.gel_frame()
        else:
            origin[i], axes[i] = scene.index_pad_centre(), scene.index_tip_axes()
    return FingerKinematics(postures, origin, axes)


@dataclass(frozen=True)
class ActionSet:
    """The filtered postures of the seven moving joints, and where their index tip sits."""

    actions: FloatArray  # (n, 7) rad, index 1-3 then thumb 0-3
    tip_in_gel: FloatArray  # (n, 3) m, the index sphere's centre in the thumb's gel frame
    grid_size: int  # postures of the full eight-joint grid

    def __len__(self) -> int:
        return len(self.actions)


def _voxel_keys(points: FloatArray) -> npt.NDArray[np.int64]:
    k = np.floor(points / CELL).astype(np.int64) + 10_000
    return np.asarray((k[:, 0] * 100_000 + k[:, 1]) * 100_000 + k[:, 2])


def _near_any(targets: FloatArray, points: FloatArray) -> npt.NDArray[np.bool_]:
    """Coarse pass: which targets have a point in their own or a neighbouring voxel."""
    occupied = np.unique(_voxel_keys(points))
    near = np.zeros(len(targets), dtype=bool)
    for offset in product((-CELL, 0.0, CELL), repeat=3):
        near |= np.isin(_voxel_keys(targets + np.array(offset)), occupied)
    return near


def filter_actions(scene: RollScene, radius: float | None = None) -> ActionSet:
    """The postures that hold an object of ``radius`` (default: the scene's) between the tips."""
    r = scene.object.radius if radius is None else radius
    index = finger_kinematics(scene, allegro.INDEX[1:], {allegro.INDEX[0]: 0.0})
    thumb = finger_kinematics(scene, allegro.THUMB, {})
    gap = TIP_RADIUS + 2 * r
    z_range = (gap - SQUEEZE[1], gap - SQUEEZE[0])
    palmar = index.axes[:, :, 0]  # (n_index, 3): the tip frame's +x
    kept_i: list[npt.NDArray[np.intp]] = []
    kept_t: list[npt.NDArray[np.intp]] = []
    local_all: list[FloatArray] = []
    candidates = np.nonzero(_near_any(thumb.origin + thumb.axes[:, :, 2] * gap, index.origin))[0]
    for start in range(0, len(candidates), BLOCK):
        block = candidates[start:start + BLOCK]
        rot = thumb.axes[block]
        # the index tips in each thumb posture's gel frame: (p - o) R, one matmul per block
        local = np.matmul(index.origin[None], rot) - np.einsum("bji,bj->bi", rot, thumb.origin[block])[:, None, :]
        inside = ((np.abs(local[..., 0]) <= BOX_X) & (np.abs(local[..., 1]) <= BOX_Y)
                  & (local[..., 2] >= z_range[0]) & (local[..., 2] <= z_range[1]))
        b, n = np.nonzero(inside)
        facing = np.einsum("bj,bj->b", rot[b][:, :, 2], palmar[n]) <= -math.cos(FACING)
        b, n = b[facing], n[facing]
        kept_t.append(block[b])
        kept_i.append(n)
        local_all.append(local[b, n])
    t_idx, i_idx = np.concatenate(kept_t), np.concatenate(kept_i)
    actions = np.concatenate([index.postures[i_idx], thumb.postures[t_idx]], axis=1)
    free = np.array([not _fingers_collide(scene, a) for a in actions], dtype=bool)
    return ActionSet(actions[free], np.concatenate(local_all)[free], grid_size())


def _fingers_collide(scene: RollScene, moving: FloatArray) -> bool:
    """Whether the index and thumb (the Digit's housing included) touch at this posture."""
    scene.pose_hand(full_posture(moving))
    scene.park_object()
    mujoco.mj_forward(scene.model, scene.data)
    return bool(scene.data.ncon > 0)
