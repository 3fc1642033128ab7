"""Min-max normalisation to [-1, 1] with statistics that ship with a model (seeds 000-002).

``x_norm = 2 (x - low) / max(high - low, eps) - 1`` per element of each quantity, in raw units:
``joints`` (8,) rad, ``wrench`` (12,) N and N*m, ``tactile`` (2, 24, 3) N per taxel (index then
thumb, x y z), and for controllers that learn corrections to posture interpolation
``correction`` (8,) rad. A constant element (a dead taxel) maps to -1. The task parameter is already in
[-1, 1] and is passed through. ``to_dict()`` is plain JSON, the same form as
``handsdk.models.normalisation.Normalisation`` (``{"ranges": {key: {"low": .., "high": ..}}}``),
so a model card can embed it and either class can read it.

>>> import numpy as np
>>> n = Normalizer.fit({"joints": np.array([[0.0] * 8, [1.0] * 8])})
>>> float(n.normalise("joints", np.full(8, 0.75))[0])
0.5
>>> normalizer_from_dict(n.to_dict()) == n
True
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

EPS = 1e-9
NORMALISED_KEYS = ("joints", "wrench", "tactile", "correction", "goal_correction")


@dataclass(frozen=True, eq=False)
class Normalizer:
    """Per-quantity (low, high) bounds in raw units; a key without bounds passes unchanged."""

    ranges: dict[str, tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]] = field(default_factory=dict)

    @classmethod
    def fit(cls, data: Mapping[str, npt.ArrayLike]) -> Normalizer:
        """Bounds from raw data, ``data[key]`` shaped ``(N, *raw_shape)``, per element."""
        ranges = {}
        for key, values in data.items():
            if key in NORMALISED_KEYS:
                arr = np.asarray(values, dtype=np.float64)
                ranges[key] = (arr.min(axis=0), arr.max(axis=0))
        return cls(ranges)

    def normalise(self, key: str, raw: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Raw units -> [-1, 1] (outside the fitted range maps outside; not clipped)."""
        arr = np.asarray(raw, dtype=np.float64)
        if key not in self.ranges:
            return arr
        low, high = self.ranges[key]
        return 2.0 * (arr - low) / np.maximum(high - low, EPS) - 1.0

    def denormalise(self, key: str, value: npt.ArrayLike) -> npt.NDArray[np.float64]:
        arr = np.asarray(value, dtype=np.float64)
        if key not in self.ranges:
            return arr
        low, high = self.ranges[key]
        return low + (arr + 1.0) * 0.5 * np.maximum(high - low, EPS)

    def to_dict(self) -> dict[str, Any]:
        return {"ranges": {k: {"low": lo.tolist(), "high": hi.tolist()} for k, (lo, hi) in self.ranges.items()}}

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Normalizer) or set(self.ranges) != set(other.ranges):
            return False
        return all(
            np.array_equal(self.ranges[k][0], other.ranges[k][0])
            and np.array_equal(self.ranges[k][1], other.ranges[k][1])
            for k in self.ranges
        )


def normalizer_to_dict(normalizer: Normalizer) -> dict[str, Any]:
    return normalizer.to_dict()


def normalizer_from_dict(data: Mapping[str, Any]) -> Normalizer:
    """Inverse of :meth:`Normalizer.to_dict` (also reads a ``Normalisation`` model's dump)."""
    ranges = data.get("ranges", data)
    return Normalizer({
        k: (np.asarray(v["low"], dtype=np.float64), np.asarray(v["high"], dtype=np.float64))
        for k, v in ranges.items()
    })
