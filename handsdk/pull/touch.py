"""Seed 004's state of the hand: 7 motor angles and the 14-value touch state (Sec. III).

"The motor state consists of 7 parameters (3 motors for the index finger, 4 for the thumb) and
the touch state includes 14 parameters: two 6-axis force/torque sensors (in the fingertips of the
thumb and index finger) and the two springs in the index finger." Touch-state order: index F/T
(fx fy fz tx ty tz, N and N*m, sensor frame), thumb F/T, index MP1 and DIP spring displacements
(rad). The skin enters only the SVM's features, as each fingertip's summed pressure (Sec. V).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.samples import FloatArray, Observation
from handsdk.regrasp.features import FINGERTIPS, MOTORS, SPRINGS, fingertip_skin_sensors

N_MOTORS = len(MOTORS)  # 7
N_TOUCH = 6 * len(FINGERTIPS) + len(SPRINGS)  # 14
FT = slice(0, 12)
SPRING = slice(12, 14)


@dataclass(frozen=True)
class HandReading:
    """One step: ``motors`` (7,) rad, ``touch`` (14,), ``skin`` (2,) summed counts (index, thumb)."""

    motors: FloatArray
    touch: FloatArray
    skin: FloatArray


def read_hand(obs: Observation, skin: str = "skin") -> HandReading:
    """The seed's state of one observation of a TWENDY-ONE rig (F/T named ``index`` and ``thumb``).

    Raises:
        ConfigurationError: the observation lacks the springs or a fingertip's F/T.
    """
    springs = obs.hand.spring_displacements
    missing = [n for n in FINGERTIPS if n not in obs.wrenches]
    if springs is None or missing:
        raise ConfigurationError(f"seed 004's touch state needs the index springs and both fingertips' F/T; "
                                 f"missing {missing or ['spring displacements']}")
    ft = np.concatenate([obs.wrenches[f].vector for f in FINGERTIPS])
    touch = np.concatenate([ft, np.asarray(springs)[list(SPRINGS)]])
    sums = np.zeros(2)
    if skin in obs.tactile:
        counts = obs.tactile[skin].counts[:, 2]
        rows = np.asarray(fingertip_skin_sensors())
        half = len(rows) // 2
        sums = np.array([counts[rows[:half]].sum(), counts[rows[half:]].sum()])
    return HandReading(np.asarray(obs.hand.positions)[list(MOTORS)], touch, sums)
