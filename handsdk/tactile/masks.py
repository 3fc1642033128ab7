"""Dead-taxel masks: found from unloaded samples, or listed by hand.

A taxel is dead when its readings are stuck (no noise at all on every axis), pinned at the chip's
limits, or its rest value sits far from its neighbours' (a broken magnet or chip). Practice in
omron-sinicx/xela_ros (o2as README): a hand-kept list of defective taxels, masked out; both are
offered. The mask goes in :attr:`TactileCalibration.dead`, which zeroes those forces.

>>> import numpy as np
>>> samples = np.random.default_rng(0).normal(30000, 5, (50, 4, 3))
>>> samples[:, 2] = 30000.0          # taxel 2 is stuck
>>> find_dead_taxels(samples).tolist()
[False, False, True, False]
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import numpy.typing as npt

from handsdk.interfaces.errors import ConfigurationError


def find_dead_taxels(samples: npt.ArrayLike, min_std: float = 0.1, saturation: tuple[float, float] = (0.0, 65535.0),
                     max_rest_deviation: float = 8000.0) -> npt.NDArray[np.bool_]:
    """Dead taxels from unloaded readings.

    Args:
        samples: (n_samples, n_taxels, 3) counts, nothing touching the array.
        min_std: counts; a taxel with less noise than this on every axis is stuck.
        saturation: lowest and highest counts; a taxel at either limit in most samples is pinned.
        max_rest_deviation: counts; a rest value this far from the median of all taxels is broken.

    Returns:
        (n_taxels,) bool, True where dead.
    """
    data = np.asarray(samples, dtype=np.float64)
    if data.ndim != 3 or data.shape[2] != 3 or data.shape[0] < 2:
        raise ConfigurationError(f"samples must be (n_samples >= 2, n_taxels, 3), got {data.shape}")
    stuck = np.all(data.std(axis=0) < min_std, axis=1)
    low, high = saturation
    pinned = np.any(np.mean((data <= low) | (data >= high), axis=0) > 0.5, axis=1)
    rest = np.median(data, axis=0)
    far = np.any(np.abs(rest - np.median(rest, axis=0)) > max_rest_deviation, axis=1)
    return np.asarray(stuck | pinned | far)


def dead_taxels_from_indices(indices: Iterable[int], n_taxels: int) -> npt.NDArray[np.bool_]:
    """A mask from a hand-kept list of defective taxel indices."""
    mask = np.zeros(n_taxels, dtype=bool)
    for index in indices:
        if not 0 <= index < n_taxels:
            raise ConfigurationError(f"taxel index {index} outside 0..{n_taxels - 1}")
        mask[index] = True
    return mask
