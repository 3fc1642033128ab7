"""Seed 004's grasp features from the kinematic and mechanical model (Sec. IV, Table I).

Every feature comes from the 7 motor angles, the 14-value touch state and (for the skin sums) the
summed fingertip skin, through :class:`handsdk.pull.kinematics.HandKinematics`; the sphere's size
is never a feature (Sec. V). Forces are the F/T readings turned into the world frame by the
fingertip's orientation. Table I, 58 values here (the seed counts "up to 63" without listing the
rest):

* F/T in both fingertips (12); force and moment magnitudes (4); the angle between the two
  forces and between the two moments (2); the index force along the MP spring's direction (the
  way the fingertip moves when the MP1 spring gives, Fig. 10) (1); each fingertip's force towards
  the other's pad centre (2); the MP1 and DIP spring displacements (2); the skin sums (2); the
  distance between the pad centres (1);
* control error severity (Sec. V): each joint moved +5 and -5 degrees; the difference of the pad
  distance between the two, without springs (7 + sum) and with springs, where the index's springs
  absorb the change within the index's sagittal plane so only the part along the MP1 axis remains
  (7 + sum); and the effect on the MP1 and on the DIP spring: the spring rotation that alone would
  absorb the in-plane change (its component along the way that spring moves the pad, over the
  lever) (7 + sum each).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from handsdk.pull.kinematics import MOTOR_NAMES, HandKinematics, twendy_kinematics
from handsdk.pull.touch import FT, SPRING

Array = npt.NDArray[np.float64]
ERROR = np.radians(5.0)  # Sec. V: "a change of +5 and -5 deg was simulated"
JOINTS = tuple(n.replace("_", " ") for n in MOTOR_NAMES)

FEATURE_NAMES: tuple[str, ...] = (
    *(f"{f} {c}" for f in ("index", "thumb") for c in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")),
    "index |F|", "thumb |F|", "index |M|", "thumb |M|",
    "force angle", "moment angle",
    "index force in MP spring direction",
    "index force towards thumb", "thumb force towards index",
    "MP1 spring", "DIP spring",
    "index skin sum", "thumb skin sum",
    "fingertip distance",
    *(f"severity {j} (springs)" for j in JOINTS), "severity sum (springs)",
    *(f"severity {j} (no springs)" for j in JOINTS), "severity sum (no springs)",
    *(f"MP spring effect {j}" for j in JOINTS), "MP spring effect sum",
    *(f"DIP spring effect {j}" for j in JOINTS), "DIP spring effect sum",
)
SIMPLE = ("force angle", "index |F|", "thumb |F|")  # Sec. IV's three


def _unit(v: Array) -> Array:
    return np.asarray(v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12))


def _angle(a: Array, b: Array) -> Array:
    cos = np.sum(_unit(a) * _unit(b), axis=-1)
    return np.asarray(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))


def world_wrenches(frames: dict[str, Array], touch: Array) -> tuple[Array, Array, Array, Array]:
    """Index force, thumb force, index moment, thumb moment (..., 3), world frame."""
    ft = touch[..., FT].reshape(*touch.shape[:-1], 2, 6)
    out = []
    for k, part in ((0, slice(0, 3)), (1, slice(0, 3)), (0, slice(3, 6)), (1, slice(3, 6))):
        rot = frames["index_rot" if k == 0 else "thumb_rot"]
        out.append(np.einsum("...ij,...j->...i", rot, ft[..., k, part]))
    return out[0], out[1], out[2], out[3]


def simple_features(motors: npt.ArrayLike, touch: npt.ArrayLike,
                    kinematics: HandKinematics | None = None) -> Array:
    """(..., 3): Sec. IV's angle between the fingertip forces (deg), |F| index, |F| thumb (N)."""
    kin = kinematics or twendy_kinematics()
    h = np.asarray(touch, dtype=float)
    frames = kin.frames(motors, h[..., SPRING])
    fi, ft, _, _ = world_wrenches(frames, h)
    return np.stack([_angle(fi, ft), np.linalg.norm(fi, axis=-1), np.linalg.norm(ft, axis=-1)], axis=-1)


def _severities(kin: HandKinematics, motors: Array, springs: Array) -> Array:
    """(N, 28): per joint, severity with springs, without, effect on MP1, effect on DIP."""
    n = len(motors)
    steps = np.concatenate([np.eye(7) * ERROR, -np.eye(7) * ERROR])  # (14, 7)
    q = motors[:, None, :] + steps[None]
    f = kin.frames(q, np.broadcast_to(springs[:, None, :], (n, 14, 2)))
    v = f["index_pad"] - f["thumb_pad"]  # (N, 14, 3)
    dv = v[:, :7] - v[:, 7:]
    plus, minus = np.linalg.norm(v[:, :7], axis=-1), np.linalg.norm(v[:, 7:], axis=-1)
    base = kin.frames(motors, springs)
    axis = base["mp1_axis"][:, None, :]  # normal of the index's sagittal plane
    across = np.sum(dv * axis, axis=-1, keepdims=True) * axis
    v0 = (base["index_pad"] - base["thumb_pad"])[:, None, :]
    with_springs = np.abs(np.linalg.norm(v0 + across / 2, axis=-1) - np.linalg.norm(v0 - across / 2, axis=-1))
    in_plane = dv - across
    effects = []
    for part in ("mp1", "dip"):
        lever = base["index_pad"] - base[f"{part}_anchor"]
        tangent = np.cross(base[f"{part}_axis"], lever)
        r2 = np.maximum(np.sum(tangent**2, axis=-1, keepdims=True), 1e-12)
        effects.append(np.abs(np.sum(in_plane * (tangent / r2)[:, None, :], axis=-1)))
    return np.concatenate([with_springs, np.abs(plus - minus), *effects], axis=1)


def grasp_features(motors: npt.ArrayLike, touch: npt.ArrayLike, skin: npt.ArrayLike,
                   kinematics: HandKinematics | None = None) -> Array:
    """(N, 58) Table I features, :data:`FEATURE_NAMES` order, for states (N, 7), (N, 14), (N, 2)."""
    kin = kinematics or twendy_kinematics()
    q, h, s = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (motors, touch, skin))
    springs = h[:, SPRING]
    frames = kin.frames(q, springs)
    fi, ft, mi, mt = world_wrenches(frames, h)
    towards = _unit(frames["thumb_pad"] - frames["index_pad"])
    lever = frames["index_pad"] - frames["mp1_anchor"]
    mp_dir = _unit(np.cross(frames["mp1_axis"], lever))
    sev = _severities(kin, q, springs)
    blocks = [sev[:, 7 * k:7 * (k + 1)] for k in range(4)]
    return np.column_stack([
        h[:, FT],
        np.linalg.norm(fi, axis=-1), np.linalg.norm(ft, axis=-1), np.linalg.norm(mi, axis=-1), np.linalg.norm(mt, axis=-1),
        _angle(fi, ft), _angle(mi, mt),
        np.sum(fi * mp_dir, axis=-1),
        np.sum(fi * towards, axis=-1), np.sum(ft * -towards, axis=-1),
        springs, s,
        np.linalg.norm(frames["index_pad"] - frames["thumb_pad"], axis=-1),
        *(np.column_stack([b, b.sum(axis=1)]) for b in blocks),
    ])
