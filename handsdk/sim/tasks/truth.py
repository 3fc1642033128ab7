"""What a demonstrator that sees the object reads in simulation: the true contacts on the pads
and the grip force, from the world's ground truth (a teleoperator's eyes, not a sensor)."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import numpy.typing as npt

from handsdk.rig import Rig
from handsdk.sim.entities.fingertip import PAD_SEMI_AXES
from handsdk.sim.tasks.base import world_of

PADS = ("index", "thumb")


def pad_coordinates(contacts: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """(2, 2) (height m, angle rad) per pad -> (4,) m: index height, index arc, thumb height,
    thumb arc."""
    c = np.asarray(contacts, dtype=float)
    return np.array([c[0, 0], c[0, 1] * PAD_SEMI_AXES[1], c[1, 0], c[1, 1] * PAD_SEMI_AXES[1]])


class GroundTruth:
    """The true state of the pinch on a simulated rig.

    Raises:
        ConfigurationError: the rig is not simulated.
    """

    def __init__(self, rig: Rig) -> None:
        self._world = world_of(rig)

    def contacts(self) -> npt.NDArray[np.float64] | None:
        """The true contacts now as :func:`pad_coordinates`; None unless both pads touch."""
        index, thumb = (self._world.contact_location(pad) for pad in PADS)
        return None if index is None or thumb is None else pad_coordinates([index, thumb])

    def grip_force(self) -> float:
        """N, the summed magnitude of the object's pad contact forces on both fingertips."""
        return sum(float(np.linalg.norm(c.force)) for pad in PADS for c in self._world.contacts(pad)
                   if c.geom == "pad")

    @contextmanager
    def exact_encoders(self) -> Iterator[None]:
        """Within it, placements draw no encoder error: a model of the nominal hand."""
        with self._world.exact_encoders():
            yield
