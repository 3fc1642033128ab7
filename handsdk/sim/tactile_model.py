"""Simulated taxels: binned contact forces on the pad -> per-taxel tri-axial sensor counts.

MuJoCo's ``touch_grid`` sensor (one per fingertip, :func:`handsdk.sim.entities.fingertip.add_taxel_sensor`)
hands us, inside ``mj_step``, each contact force binned by direction onto the layout's grid:
normal, shear across the grid and shear along it, in newtons. A magnetic taxel (uSkin) reads the
deformation of the skin above it, so a contact is felt by its neighbours too: we spread each
cell's force over the taxels with a Gaussian kernel (``spread`` cells), conserving force, and
express it in each taxel's frame (x along the finger towards the tip, y around it, z the outward
normal, pressing positive). Then the chip's imperfections, each switchable
(:class:`~handsdk.sim.config.TactileEffects`): white noise, a random-walk drift per taxel and
axis, quantisation to whole counts and saturation at the 16-bit range.
"""

from __future__ import annotations

import numpy as np

from handsdk.interfaces.layout import TactileLayout
from handsdk.sim.config import TactileEffects


def crosstalk(layout: TactileLayout, spread: float) -> np.ndarray:
    """(n_taxels, rows*cols): how much of a force in each grid cell each taxel feels. Columns
    sum to 1 (a force is felt in full, shared by the taxels around it)."""
    rows, cols = layout.grid_shape
    cells = np.array([(r, c) for r in range(rows) for c in range(cols)], dtype=float)
    d2 = ((layout.cells[:, None, :] - cells[None, :, :]) ** 2).sum(axis=-1)
    kernel = np.exp(-d2 / (2 * spread**2))
    out: np.ndarray = kernel / kernel.sum(axis=0, keepdims=True)
    return out


class TaxelModel:
    """Taxel readout of ``n_arrays`` fingertips sharing one layout, each with its own drift.

    Args:
        layout: the layout (grid, rest counts, sensitivity, saturation).
        effects: which imperfections to apply.
        rng: the world's random generator (seeded).
        n_arrays: how many fingertips.
        spread: grid cells, standard deviation of the skin's crosstalk (0.6: a contact on one
            taxel is also felt, at about a quarter, by its four neighbours).
    """

    def __init__(self, layout: TactileLayout, effects: TactileEffects, rng: np.random.Generator,
                 n_arrays: int = 1, spread: float = 0.6) -> None:
        self.layout = layout
        self.effects = effects
        self.rng = rng
        self.n_arrays = n_arrays
        # One linear map from the flattened grid (3 channels x cells) to the flattened taxel
        # forces (taxels x 3): crosstalk, the channel-to-axis permutation and the sign in one
        # matmul. taxel x (towards the tip) = -(grid rows, towards the base); y (around) =
        # grid columns; z = normal.
        k = crosstalk(layout, spread)  # (n, cells)
        n, cells = k.shape
        linear = np.zeros((n, 3, 3, cells))
        linear[:, 0, 2] = -k
        linear[:, 1, 1] = k
        linear[:, 2, 0] = k
        self._linear = linear.reshape(n * 3, 3 * cells).T.copy()
        self._drift = np.zeros((n_arrays, layout.n_taxels, 3))
        self._drifts = effects.drift and effects.drift_counts_per_s > 0
        self._noisy = effects.noise and effects.noise_counts > 0
        self._drift_step: dict[float, float] = {}  # counts per unit draw, by readout period

    def reset(self) -> None:
        self._drift[:] = 0.0

    def forces(self, binned: np.ndarray) -> np.ndarray:
        """Ideal taxel forces (n_arrays, n_taxels, 3) N in taxel frames.

        Args:
            binned: (n_arrays, 3, rows, cols) touch-grid output: normal, shear along the
                grid's columns (around the finger), shear along its rows (towards the base).
        """
        flat: np.ndarray = binned.reshape(self.n_arrays, -1) @ self._linear
        return flat.reshape(self.n_arrays, -1, 3)

    @property
    def n_draws(self) -> int:
        """How many standard normal numbers one :meth:`counts` call uses."""
        return 2 * self._drift.size if self._drifts or self._noisy else 0

    def counts(self, taxel_forces: np.ndarray, dt: float, draws: np.ndarray | None = None) -> np.ndarray:
        """Raw counts, same shape as ``taxel_forces``, with the configured effects.

        ``draws``: :attr:`n_draws` standard normal numbers (the world draws every sensor's in one
        call), or None to draw them from ``rng`` here.
        """
        fx = self.effects
        counts = taxel_forces * self.layout.counts_per_newton
        counts += self.layout.rest_counts
        if self._drifts or self._noisy:
            shape = (2, *counts.shape)  # one draw for both effects
            draws = self.rng.standard_normal(shape) if draws is None else draws.reshape(shape)
            if self._drifts:
                step = self._drift_step.get(dt)
                if step is None:
                    step = self._drift_step[dt] = fx.drift_counts_per_s * float(np.sqrt(dt))
                draws[0] *= step
                self._drift += draws[0]
                counts += self._drift
            if self._noisy:
                draws[1] *= fx.noise_counts
                counts += draws[1]
        if fx.quantise:
            np.rint(counts, out=counts)
        if fx.saturate:
            low, high = self.layout.saturation_counts
            np.maximum(counts, low, out=counts)
            np.minimum(counts, high, out=counts)
        return np.asarray(counts)
