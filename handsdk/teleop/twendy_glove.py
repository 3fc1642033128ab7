"""Seed 000's mapping of a 22-sensor CyberGlove to the TWENDY-ONE index and thumb, as data.

Seed 000 Sec. III-B: "the most distal index flexion measurement is ignored, and the proximal
thumb flexion and thumb abduction sensor are added to move the CM2 joint of the robot. The
proximal thumb flexion is also used for the robot's CM1 joint. For the other joints of the thumb
and index finger there is a clear correspondence". The CyberGlove's thumb flexions run
thumb_rotate (most proximal), thumb_mpj, thumb_ij (reference C), so "proximal thumb flexion" is
``thumb_rotate``. A right glove drove a left hand "like in a mirror": flexions map one to one, the
index abduction with its sign flipped (our reading; the sign is not given). Unit weights are an
estimate (the seeds give none): the glove's calibration carries the scale.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from handsdk.hands import twendy_one as t1
from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.glove import GloveFrame, GloveSpec
from handsdk.interfaces.samples import FloatArray
from handsdk.interfaces.specs import HandSpec


@dataclass(frozen=True)
class GloveMapping:
    """motor = sum of weight * sensor angle over its terms (rad); unmapped motors keep a base posture.

    Attributes:
        terms: motor name -> ((sensor name, weight), ...).
        ignored: sensors the mapping leaves out on purpose.
    """

    terms: Mapping[str, tuple[tuple[str, float], ...]]
    ignored: tuple[str, ...] = ()
    source: str = ""

    def matrix(self, glove: GloveSpec, hand: HandSpec) -> np.ndarray:
        """(n_motors, n_sensors): rows of unmapped motors are zero."""
        w = np.zeros((hand.n_motors, glove.n_sensors))
        for motor, terms in self.terms.items():
            if motor not in hand.motor_names:
                raise ConfigurationError(f"glove mapping drives {motor!r}, which {hand.name} does not have")
            for sensor, weight in terms:
                w[hand.motor_names.index(motor), glove.index(sensor)] += weight
        return w

    def driven(self, hand: HandSpec) -> tuple[int, ...]:
        return tuple(hand.motor_names.index(m) for m in self.terms)

    def targets(self, frame: GloveFrame, glove: GloveSpec, hand: HandSpec, base: npt.ArrayLike) -> FloatArray:
        """Motor targets (rad, (n_motors,)): the mapped motors from the frame, the others ``base``."""
        w = self.matrix(glove, hand)
        out = np.array(base, dtype=np.float64)
        driven = list(self.driven(hand))
        out[driven] = (w @ frame.angles)[driven]
        return np.asarray(np.clip(out, hand.lower, hand.upper), dtype=np.float64)


SEED000_MAPPING = GloveMapping(
    terms={
        "index_mp2": (("middle_index_ab", -1.0),),  # mirrored abduction
        "index_mp1": (("index_mpj", 1.0),),
        "index_pip": (("index_pij", 1.0),),  # the DIP follows through the coupling
        "thumb_cm1": (("thumb_rotate", 1.0),),
        "thumb_cm2": (("thumb_rotate", 1.0), ("thumb_ab", 1.0)),
        "thumb_mp": (("thumb_mpj", 1.0),),
        "thumb_ip": (("thumb_ij", 1.0),),
    },
    ignored=("index_dij",),
    source="seed 000 Sec. III-B; weights and the abduction's sign are estimates",
)

PARKED = t1.HOME  # the fingers the mapping leaves out hold the home posture
