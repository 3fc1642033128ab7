"""The PCA baseline (seed 000 Sec. VI-D): principal components of the normalised sensor vector as
the controller's features, in place of the autoencoder's."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from handsdk.interfaces.errors import ConfigurationError


@dataclass(frozen=True)
class Pca:
    """``components`` (k, n) orthonormal rows, ``mean`` (n,)."""

    mean: np.ndarray
    components: np.ndarray

    @classmethod
    def fit(cls, values: npt.ArrayLike, n_components: int) -> Pca:
        """Raises ConfigurationError: more components than the data has dimensions or samples."""
        x = np.asarray(values, dtype=float)
        if not 1 <= n_components <= min(x.shape):
            raise ConfigurationError(f"PCA of {x.shape[0]} samples of {x.shape[1]} values cannot keep "
                                     f"{n_components} components")
        mean = x.mean(axis=0)
        _, _, vt = np.linalg.svd(x - mean, full_matrices=False)
        return cls(mean, vt[:n_components])

    def transform(self, values: npt.ArrayLike) -> np.ndarray:
        return np.asarray((np.asarray(values, dtype=float) - self.mean) @ self.components.T)
