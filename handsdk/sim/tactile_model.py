"""Simulated taxels: contact forces on the pad -> per-taxel tri-axial readings in sensor counts.

A magnetic taxel (uSkin) reads the deformation of the skin above it, so a contact is felt by the
taxels around it, falling off with distance. We spread each contact force over the taxels with a
Gaussian kernel (``sigma`` m), normalised so that a contact on a taxel hands its full force to
the grid around it, and express it in each taxel's frame (x along the finger, y around it, z the
outward normal, pressing positive). Then the sensor's imperfections, each switchable
(:class:`~handsdk.sim.config.TactileEffects`): white noise, a random-walk drift per taxel and axis,
quantisation to whole counts and saturation at the 16-bit range.
"""

from __future__ import annotations

import numpy as np

from handsdk.interfaces.layout import TactileLayout
from handsdk.sim.config import TactileEffects
from handsdk.sim.entities.fingertip import TaxelGeometry


class TaxelModel:
    """Per-fingertip taxel readout with its own drift state.

    Args:
        geometry: taxel positions and frames in the fingertip frame.
        layout: the layout (rest counts, sensitivity, saturation).
        effects: which imperfections to apply.
        rng: the world's random generator (seeded).
        sigma: m, how far a contact spreads (about half the taxel pitch: one skin thickness).
    """

    def __init__(self, geometry: TaxelGeometry, layout: TactileLayout, effects: TactileEffects,
                 rng: np.random.Generator, sigma: float = 0.0025) -> None:
        self.geometry = geometry
        self.layout = layout
        self.effects = effects
        self.rng = rng
        self.sigma = sigma
        pitch_area = float(np.prod(layout.pitch))
        self._norm = pitch_area / (2 * np.pi * sigma**2)
        self._drift = np.zeros((layout.n_taxels, 3))

    def reset(self) -> None:
        self._drift[:] = 0.0

    def forces(self, points: np.ndarray, forces: np.ndarray) -> np.ndarray:
        """Ideal taxel forces (n_taxels, 3) N in taxel frames.

        Args:
            points: (k, 3) contact positions, fingertip frame, m.
            forces: (k, 3) force the object exerts on the pad at each contact, fingertip frame, N.
        """
        n = self.layout.n_taxels
        if len(points) == 0:
            return np.zeros((n, 3))
        d2 = ((self.geometry.positions[:, None, :] - points[None, :, :]) ** 2).sum(axis=-1)
        weights = np.exp(-d2 / (2 * self.sigma**2)) * self._norm  # (n, k)
        spread = weights @ forces  # (n, 3) fingertip frame
        local = np.einsum("nij,nj->ni", self.geometry.frames, spread)
        local[:, 2] = -local[:, 2]  # pressing (force into the pad) reads positive z
        return local

    def counts(self, taxel_forces: np.ndarray, dt: float) -> np.ndarray:
        """Raw counts (n_taxels, 3) from ideal taxel forces, with the configured effects."""
        fx = self.effects
        counts = self.layout.rest_counts + taxel_forces * self.layout.counts_per_newton
        if fx.drift and fx.drift_counts_per_s > 0:
            self._drift += self.rng.normal(0.0, fx.drift_counts_per_s * np.sqrt(dt), self._drift.shape)
            counts = counts + self._drift
        if fx.noise and fx.noise_counts > 0:
            counts = counts + self.rng.normal(0.0, fx.noise_counts, counts.shape)
        if fx.quantise:
            counts = np.rint(counts)
        if fx.saturate:
            counts = np.clip(counts, *self.layout.saturation_counts)
        return counts
