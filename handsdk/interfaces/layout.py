"""Tactile layouts: where each taxel of an array sits, and how its counts map to newtons.

A layout is data (``handsdk/layouts/*.json``), never code. Each taxel has a cell ``(row, col)`` on a
rectangular grid (the map a CNN takes, zeros where no taxel sits: seed 001 Fig. 3) and a surface
coordinate used by simulators to place it. Row 0 is nearest the fingertip's end; columns run
across the finger (col 0 on the finger's radial side for a right hand).

This module imports nothing from drivers/, sim/ or replay/.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from handsdk.interfaces.samples import FloatArray


@dataclass(frozen=True)
class TactileLayout:
    """The geometry and calibration of one tactile module.

    Attributes:
        name: layout id, e.g. ``"seed_fingertip_24"``.
        model: vendor model string it corresponds to (XELA ``"uSCuAH"``, ``"uSPa44"``...), or "".
        grid_shape: (rows, cols) of the map.
        cells: (n_taxels, 2) int, (row, col) of each taxel, in the order of the device's readings.
        pitch: (2,) m, taxel spacing along rows and across columns on the surface.
        surface: ``"fingertip"`` (wrapped on a curved pad) or ``"flat"``.
        rest_counts: (3,) counts at rest (x, y centred near midscale, z at its unloaded value).
        counts_per_newton: (3,) counts per N for x, y shear and z normal (nominal sensitivity).
        saturation_counts: (2,) lowest and highest count the chip can report (16-bit).
        max_normal_force: N per taxel the vendor says not to exceed.
        source: where the layout comes from.
    """

    name: str
    model: str
    grid_shape: tuple[int, int]
    cells: npt.NDArray[np.int64]
    pitch: FloatArray
    surface: str
    rest_counts: FloatArray
    counts_per_newton: FloatArray
    saturation_counts: tuple[float, float]
    max_normal_force: float
    source: str = ""

    @property
    def n_taxels(self) -> int:
        return int(self.cells.shape[0])

    @property
    def mask(self) -> npt.NDArray[np.bool_]:
        """(rows, cols) True where a taxel sits."""
        mask = np.zeros(self.grid_shape, dtype=bool)
        mask[self.cells[:, 0], self.cells[:, 1]] = True
        return mask

    def to_grid(self, values: npt.ArrayLike) -> FloatArray:
        """Scatter per-taxel values onto the grid, zeros where no taxel sits.

        Args:
            values: (..., n_taxels, channels) per-taxel values.

        Returns:
            (..., channels, rows, cols), channel-first as torch convolutions take it.
        """
        arr = np.asarray(values, dtype=np.float64)
        rows, cols = self.grid_shape
        grid = np.zeros(arr.shape[:-2] + (arr.shape[-1], rows, cols))
        grid[..., self.cells[:, 0], self.cells[:, 1]] = np.moveaxis(arr, -1, -2)
        return grid

    def from_grid(self, grid: npt.ArrayLike) -> FloatArray:
        """Inverse of :meth:`to_grid`: (..., channels, rows, cols) -> (..., n_taxels, channels)."""
        arr = np.asarray(grid, dtype=np.float64)
        return np.moveaxis(arr[..., self.cells[:, 0], self.cells[:, 1]], -2, -1)
