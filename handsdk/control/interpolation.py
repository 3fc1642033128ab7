"""Posture interpolation (seeds 001 and 002: joint targets interpolated from a start posture to a
goal posture, the seeds' baseline and their way of collecting demonstrations).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import numpy.typing as npt


def interpolate(start: npt.ArrayLike, goal: npt.ArrayLike, fraction: float) -> np.ndarray:
    """Linear interpolation in joint space; ``fraction`` is clamped to [0, 1].

    >>> interpolate([0.0, 1.0], [1.0, 3.0], 0.5).tolist()
    [0.5, 2.0]
    """
    a = float(np.clip(fraction, 0.0, 1.0))
    s, g = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    out: np.ndarray = s + a * (g - s)
    return out


def blend(postures: Mapping[float, npt.ArrayLike], parameter: float) -> np.ndarray:
    """Piecewise-linear blend of postures keyed by a task parameter (twist -1 ... push +1)."""
    keys = sorted(postures)
    p = float(np.clip(parameter, keys[0], keys[-1]))
    for lo, hi in zip(keys, keys[1:]):
        if p <= hi:
            return interpolate(postures[lo], postures[hi], (p - lo) / (hi - lo) if hi > lo else 0.0)
    return np.asarray(postures[keys[-1]], dtype=float)
