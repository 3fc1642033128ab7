"""The maps a CNN takes: taxels scattered on the layout's grid, zeros where no taxel sits.

Seed 001 (Sec. III-B, Fig. 3) feeds each fingertip's 24 tri-axial taxels as a 6x5x3 map with zeros
in the six cells without a sensor; :meth:`TactileLayout.to_grid` does one frame, this module
stacks frames and gives the mask.

>>> from handsdk.layouts import load_layout
>>> layout = load_layout("seed_fingertip_24")
>>> grid_mask(layout).shape, int(grid_mask(layout).sum())
((6, 5), 24)
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
import numpy.typing as npt

from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.layout import TactileLayout
from handsdk.interfaces.samples import FloatArray, TactileFrame


def grid_mask(layout: TactileLayout) -> npt.NDArray[np.bool_]:
    """(rows, cols) True where a taxel sits."""
    return layout.mask


def frames_to_grids(frames: Sequence[TactileFrame], layout: TactileLayout,
                    values: Literal["forces", "counts"] = "forces", channels_last: bool = False) -> FloatArray:
    """Stack frames into CNN input.

    Args:
        frames: frames that follow ``layout``.
        values: which readings, newtons (``forces``) or raw ``counts``.
        channels_last: (T, rows, cols, 3) instead of torch's (T, 3, rows, cols).

    Returns:
        (T, 3, rows, cols) or (T, rows, cols, 3) float64, zeros where no taxel sits.

    Raises:
        ValueError: a frame follows another layout.
    """
    for frame in frames:
        if frame.layout != layout.name:
            raise ConfigurationError(f"frame from {frame.source!r} follows layout {frame.layout!r}, not {layout.name!r}")
    stacked = np.stack([getattr(f, values) for f in frames]) if frames else np.zeros((0, layout.n_taxels, 3))
    grids = layout.to_grid(stacked)
    return np.moveaxis(grids, 1, -1) if channels_last else grids
