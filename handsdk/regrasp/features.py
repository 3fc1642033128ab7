"""Seed 000's raw sensor vector (Sec. IV-C: 93 values), from a live observation or a recorded step.

Seed 000 used the index and the thumb only (Sec. III-A): their 7 motor angles, the index's 2
spring displacements (MP1 and DIP; the thumb has none), the two fingertip F/T sensors (12) and the
skin of those two fingertips. 93 - 7 - 2 - 12 = 72 skin values, which the TWENDY-ONE skin layout
reads as the 36 sensors on each of the two fingertips (``twendy_one_skin_241.json``'s source); the
other 169 of the 241 sensors are left out, as the seed left them. Skin values are the sensors'
8-bit counts (pressure in the z channel), F/T in N and N*m, angles in rad.
"""

from __future__ import annotations

import json
from functools import cache
from importlib import resources

import numpy as np
import numpy.typing as npt

from handsdk.hands import twendy_one as t1
from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.samples import FloatArray, Observation

SKIN_LAYOUT = "twendy_one_skin_241"
FINGERTIPS = ("index", "thumb")  # seed 000 Sec. III-A
SPRINGS = tuple(t1.SPRING_JOINTS.index(j) for j in ("index_mp1", "index_dip"))
MOTORS = t1.ACTIVE_MOTORS  # index mp2, mp1, pip; thumb cm1, cm2, mp, ip
N_MOTORS, N_SPRINGS, N_FT = len(MOTORS), len(SPRINGS), 6 * len(FINGERTIPS)
N_SKIN = 72
N_SENSORS = N_MOTORS + N_SPRINGS + N_FT + N_SKIN  # 93, seed 000 Sec. IV-C
PROPRIOCEPTION = slice(0, N_MOTORS + N_SPRINGS)  # what "without tactile information" keeps (Sec. V-B)


@cache
def fingertip_skin_sensors() -> tuple[int, ...]:
    """Rows of the 241-sensor skin that lie on the index and thumb fingertips (index first)."""
    text = resources.files("handsdk.layouts").joinpath(f"{SKIN_LAYOUT}.json").read_text()
    layout = json.loads(text)
    cells: dict[tuple[int, int], int] = {}
    n = 0
    for r, row in enumerate(layout["rows"]):
        for c, mark in enumerate(row):
            if mark == "x":
                cells[(r, c)] = n
                n += 1
    chosen: list[int] = []
    for finger in FINGERTIPS:
        patch = next(p for p in layout["patches"] if p["link"] == f"{finger}_fingertip")
        r0, c0 = patch["atlas_origin"]
        chosen += [cells[(r0 + r, c0 + c)] for r in range(patch["rows"]) for c in range(patch["cols"])
                   if (r0 + r, c0 + c) in cells]
    if len(chosen) != N_SKIN:
        raise ConfigurationError(f"the skin layout has {len(chosen)} fingertip sensors, seed 000's vector takes {N_SKIN}")
    return tuple(chosen)


def sensor_vector(motors: npt.ArrayLike, springs: npt.ArrayLike, wrenches: npt.ArrayLike,
                  skin_counts: npt.ArrayLike) -> FloatArray:
    """(..., 93) from motors (..., 13) rad, springs (..., 6) rad, wrenches (..., 2, 6) index then
    thumb [fx fy fz tx ty tz], skin counts (..., 241) (the z channel)."""
    m, s = np.asarray(motors, dtype=float), np.asarray(springs, dtype=float)
    w, k = np.asarray(wrenches, dtype=float), np.asarray(skin_counts, dtype=float)
    lead = m.shape[:-1]
    return np.concatenate([m[..., MOTORS], s[..., SPRINGS], w.reshape(*lead, N_FT),
                           k[..., fingertip_skin_sensors()]], axis=-1)


def observation_vector(obs: Observation, skin: str = "skin") -> FloatArray:
    """The 93 values of one observation of the TWENDY-ONE rig (skin array ``skin``, F/T sensors
    named ``index`` and ``thumb``).

    Raises:
        ConfigurationError: the observation lacks the springs, the skin or a fingertip's F/T.
    """
    springs = obs.hand.spring_displacements
    if springs is None:
        raise ConfigurationError("the regrasp needs the hand's spring displacements (a TWENDY-ONE)")
    missing = [n for n in FINGERTIPS if n not in obs.wrenches] + ([skin] if skin not in obs.tactile else [])
    if missing:
        raise ConfigurationError(f"the regrasp needs the fingertip F/T and the skin; missing {missing}")
    wrenches = np.stack([obs.wrenches[f].vector for f in FINGERTIPS])
    return sensor_vector(obs.hand.positions, springs, wrenches, obs.tactile[skin].counts[:, 2])


def resultant_forces(vectors: npt.ArrayLike) -> FloatArray:
    """(..., 2) N: the index's and the thumb's F/T force magnitude in sensor vectors (..., 93)."""
    v = np.asarray(vectors, dtype=float)
    ft = v[..., N_MOTORS + N_SPRINGS:N_MOTORS + N_SPRINGS + N_FT].reshape(*v.shape[:-1], 2, 6)
    return np.asarray(np.linalg.norm(ft[..., :3], axis=-1), dtype=np.float64)
