"""Min-max normalisation to [-1, 1] with stored statistics (seed 001 Sec. IV-A, seed 002 IV-A).

``x_norm = 2 (x - low) / (high - low) - 1`` per quantity, with ``low``/``high`` in raw units
broadcastable to the raw shape: ``joints`` (8,) rad, ``wrench`` (12,) N and N*m, ``tactile``
(2, 24, 3) N per taxel (index then thumb, x y z); ``correction`` (8,) rad for a controller whose
joint outputs are corrections to posture interpolation (``goal_correction`` (8,) rad: to its
goal). The task parameter is already in [-1, 1] and is never rescaled. The statistics travel in
a model's card, so the controller normalises exactly as its training data was normalised.

>>> import numpy as np
>>> n = Normalisation.from_arrays(joints=(np.zeros(8), np.ones(8)))
>>> float(n.normalise("joints", np.full(8, 0.75))[0])
0.5
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import numpy.typing as npt
from pydantic import BaseModel, ConfigDict, Field

from handsdk.interfaces.errors import ConfigurationError

RAW_SHAPES: dict[str, tuple[int, ...]] = {"joints": (8,), "wrench": (12,), "tactile": (2, 24, 3), "correction": (8,),
                                          "goal_correction": (8,)}
_EPS = 1e-9  # a constant channel (a dead taxel) maps to -1 instead of dividing by zero


class Range(BaseModel):
    """Raw-unit bounds of one quantity; nested lists broadcastable to its raw shape."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    low: list[float] | list[list[float]] | list[list[list[float]]]
    high: list[float] | list[list[float]] | list[list[list[float]]]


class Normalisation(BaseModel):
    """Per-quantity ranges; a quantity without a range is passed through unchanged."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    ranges: dict[str, Range] = Field(default_factory=dict)

    @classmethod
    def from_arrays(cls, **ranges: tuple[npt.ArrayLike, npt.ArrayLike]) -> Normalisation:
        """Build from ``key=(low, high)`` arrays, checking they broadcast to the raw shape."""
        out: dict[str, Range] = {}
        for key, (low, high) in ranges.items():
            if key not in RAW_SHAPES:
                raise ConfigurationError(f"no normalisation for {key!r}; known: {list(RAW_SHAPES)}")
            lo, hi = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
            try:
                np.broadcast_shapes(lo.shape, hi.shape, RAW_SHAPES[key])
            except ValueError as err:
                raise ConfigurationError(
                    f"normalisation range for {key!r} has shapes {lo.shape}/{hi.shape}, which do not"
                    f" broadcast to {RAW_SHAPES[key]}"
                ) from err
            out[key] = Range(low=lo.tolist(), high=hi.tolist())
        return cls(ranges=out)

    @classmethod
    def fit(cls, data: Mapping[str, npt.ArrayLike]) -> Normalisation:
        """Ranges from raw data, ``data[key]`` shaped ``(N, *raw_shape)``; per element."""
        return cls.from_arrays(
            **{k: (np.min(v, axis=0), np.max(v, axis=0)) for k, v in data.items() if k in RAW_SHAPES}
        )

    def bounds(self, key: str) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]] | None:
        """(low, high) of ``key`` in raw units, or None when it is passed through."""
        rng = self.ranges.get(key)
        if rng is None:
            return None
        return np.asarray(rng.low, dtype=float), np.asarray(rng.high, dtype=float)

    def _low_span(self, key: str) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        rng = self.ranges[key]
        low, high = np.asarray(rng.low, dtype=float), np.asarray(rng.high, dtype=float)
        return low, np.maximum(high - low, _EPS)

    def normalise(self, key: str, raw: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Raw units -> [-1, 1] (values outside the training range map outside, unclipped)."""
        arr = np.asarray(raw, dtype=float)
        if key not in self.ranges:
            return arr
        low, span = self._low_span(key)
        return np.asarray(2.0 * (arr - low) / span - 1.0, dtype=np.float64)

    def denormalise(self, key: str, value: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """[-1, 1] -> raw units; the inverse of :meth:`normalise`."""
        arr = np.asarray(value, dtype=float)
        if key not in self.ranges:
            return arr
        low, span = self._low_span(key)
        return np.asarray(low + (arr + 1.0) * 0.5 * span, dtype=np.float64)
