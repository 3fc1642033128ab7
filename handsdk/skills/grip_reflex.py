"""A slip reflex under a skill's targets: squeeze on while a pad goes light.

While either fingertip's taxels read less normal force than ``floor`` in all, the pinch's closing
joints (index j1 and thumb j2, :data:`~handsdk.hands.allegro.CLOSING_JOINTS`) flex on by
``rate`` rad per control step; what the reflex has added stays for the rest of the motion, up to
``most`` rad. It reads only the tactile arrays, as a controller on the hardware can.

Why: a grasp towards the base of the index pad is pressed less hard than a centred one, and the
push's motion loosens it until the object drops; the demonstrator squeezes there while it
corrects, the networks do not learn to. Not in the seeds.

>>> import numpy as np
>>> reflex = GripReflex(floor=0.1)
>>> reflex.reset()
>>> reflex.added
0.0
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from handsdk.hands import allegro
from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.samples import Observation

# N below which either pad's summed normal force makes the reflex squeeze on, under the learned
# skills whose networks read the taxels (on by default in evaluations and the demo).
GRIP_FLOOR = 0.1

FINGERTIPS = ("index", "thumb")  # the tactile arrays' (and F/T sensors') names: index, then thumb


def light_pads(obs: Observation, floor: float, pads: Sequence[str] = FINGERTIPS) -> list[bool]:
    """Per pad, whether its taxels read less than ``floor`` N of normal force in all (a missing
    array counts as light: no reading is no grip)."""
    return [pad not in obs.tactile or float(np.sum(obs.tactile[pad].forces[:, 2])) < floor for pad in pads]


@dataclass
class GripReflex:
    """Args:
    floor: N of summed taxel normal force a pad must read; below it on either pad, squeeze.
    rate: rad per control step the closing joints flex on while a pad is light.
    most: rad the reflex adds at most over one motion.
    fingertips: the tactile arrays it reads.
    """

    floor: float = GRIP_FLOOR
    rate: float = 0.0005
    most: float = 0.05
    fingertips: Sequence[str] = FINGERTIPS
    added: float = field(default=0.0, init=False)

    def __post_init__(self) -> None:
        for name in ("floor", "rate", "most"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ConfigurationError(f"grip reflex: {name} must be a finite number > 0, got {value}")

    def reset(self) -> None:
        """A new motion: nothing added yet."""
        self.added = 0.0

    def light(self, obs: Observation) -> bool:
        """Whether either pad reads less than ``floor`` N of normal force (:func:`light_pads`)."""
        return any(light_pads(obs, self.floor, self.fingertips))

    def __call__(self, obs: Observation, target: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """``target`` (16,) with the squeeze added so far, after squeezing on if ``obs`` is light."""
        if self.light(obs):
            self.added = min(self.added + self.rate, self.most)
        out = np.array(target, dtype=float)
        out[list(allegro.CLOSING_JOINTS)] += self.added
        return out
