"""Seed 004's figures as PNGs (OpenCV, through :mod:`handsdk.data.plot`'s panels): predicted and
measured F/T of one trial (Fig. 5-6) and accuracy against the number of features (Fig. 11-12)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import numpy.typing as npt

from handsdk.data.errors import StorageError
from handsdk.data.plot import PANEL_H, WIDTH, _line_panel

Array = npt.NDArray[np.float64]


def _write(img: npt.NDArray[np.uint8], path: Path) -> Path:
    if not cv2.imwrite(str(path), img):
        raise StorageError(f"could not write the figure {path} (does its folder exist? is it a .png?)")
    return path


def prediction_figure(measured: Array, predicted: Array, title: str, path: str | Path) -> Path:
    """Four panels (index force, index moment, thumb force, thumb moment) of the 12 F/T values,
    measured and predicted, (T, 14) each, against the used time steps."""
    img = np.full((4 * PANEL_H, WIDTH, 3), 255, np.uint8)
    steps = np.arange(len(measured), dtype=float)
    for k, (finger, part, unit) in enumerate((("index", "F", "N"), ("index", "M", "N*m"),
                                              ("thumb", "F", "N"), ("thumb", "M", "N*m"))):
        base = 6 * (k // 2) + 3 * (k % 2)
        series = [(f"{part}{a} {kind}", v[:, base + i]) for kind, v in (("meas", measured), ("pred", predicted))
                  for i, a in enumerate("xyz")]
        _line_panel(img, k * PANEL_H, f"{title}: {finger} {part} ({unit}) over the used time steps", steps, series)
    return _write(img, Path(path))


def accuracy_figure(n_features: Array, accuracy: Array, title: str, path: str | Path) -> Path:
    """Cross-validated accuracy against the number of features (x: features, fewest at the left)."""
    img = np.full((PANEL_H + 20, WIDTH, 3), 255, np.uint8)
    order = np.argsort(n_features)
    _line_panel(img, 0, f"{title}: accuracy vs number of features ({int(n_features.min())} to "
                f"{int(n_features.max())}, left to right)", np.asarray(n_features, dtype=float)[order],
                [("5-fold CV accuracy", np.asarray(accuracy, dtype=float)[order])])
    return _write(img, Path(path))
