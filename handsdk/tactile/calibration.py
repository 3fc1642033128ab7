"""Per-taxel calibration to newtons: fitting, and calibration files.

A file is JSON: the layout name, the (n_taxels, 3) baseline and counts-per-newton, the dead mask,
and free-text provenance (which rig, which reference sensor, when). Loading checks every shape
against the layout, so a file made for another module fails loudly.

>>> import numpy as np, tempfile, os
>>> from handsdk.layouts import load_layout
>>> from handsdk.interfaces.tactile import TactileCalibration
>>> layout = load_layout("xela_uspa44_16")
>>> path = os.path.join(tempfile.mkdtemp(), "cal.json")
>>> save_calibration(path, TactileCalibration.nominal(layout), layout, note="nominal")
>>> load_calibration(path, layout).counts_per_newton.shape
(16, 3)
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import numpy.typing as npt

from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.layout import TactileLayout
from handsdk.interfaces.samples import FloatArray
from handsdk.interfaces.tactile import TactileCalibration

FORMAT = "handsdk.tactile_calibration/1"


def fit_counts_per_newton(counts: npt.ArrayLike, forces: npt.ArrayLike, baseline: npt.ArrayLike,
                          min_force: float = 0.05) -> FloatArray:
    """Least-squares sensitivity per taxel and axis, through the baseline.

    Args:
        counts: (n_samples, n_taxels, 3) raw counts while pressing.
        forces: (n_samples, n_taxels, 3) N applied (a reference sensor per taxel, or a known
            load on a known taxel and 0 elsewhere).
        baseline: (n_taxels, 3) counts at no load.
        min_force: N; taxel axes that never saw more than this keep NaN (not fitted).

    Returns:
        (n_taxels, 3) counts per N; NaN where not fitted.
    """
    c = np.asarray(counts, dtype=np.float64) - np.asarray(baseline, dtype=np.float64)
    f = np.asarray(forces, dtype=np.float64)
    if c.shape != f.shape or c.ndim != 3:
        raise ConfigurationError(f"counts {c.shape} and forces {f.shape} must both be (n_samples, n_taxels, 3)")
    power = np.sum(f * f, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        gain = np.sum(c * f, axis=0) / power
    return np.where(np.max(np.abs(f), axis=0) > min_force, gain, np.nan)


def save_calibration(path: str | Path, calibration: TactileCalibration, layout: TactileLayout, **provenance: str) -> None:
    """Write ``calibration`` for ``layout`` as JSON; ``provenance`` strings are kept with it."""
    data = {
        "format": FORMAT,
        "layout": layout.name,
        "baseline": np.asarray(calibration.baseline).tolist(),
        "counts_per_newton": np.asarray(calibration.counts_per_newton).tolist(),
        "dead": np.asarray(calibration.dead, dtype=bool).tolist(),
        "provenance": dict(provenance),
    }
    Path(path).write_text(json.dumps(data, indent=1))


def load_calibration(path: str | Path, layout: TactileLayout) -> TactileCalibration:
    """Read a calibration file made for ``layout``.

    Raises:
        ConfigurationError: unreadable, another layout, wrong shapes, or non-positive sensitivity.
    """
    try:
        data = json.loads(Path(path).read_text())
        if data.get("format") != FORMAT:
            raise ConfigurationError(f"format {data.get('format')!r}, expected {FORMAT!r}")
        if data["layout"] != layout.name:
            raise ConfigurationError(f"made for layout {data['layout']!r}, not {layout.name!r}")
        baseline = np.array(data["baseline"], dtype=np.float64)
        gain = np.array(data["counts_per_newton"], dtype=np.float64)
        dead = np.array(data["dead"], dtype=bool)
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise ConfigurationError(f"tactile calibration {path}: {err}") from err
    n = layout.n_taxels
    if baseline.shape != (n, 3) or gain.shape != (n, 3) or dead.shape != (n,):
        raise ConfigurationError(f"tactile calibration {path}: shapes {baseline.shape}, {gain.shape}, "
                                 f"{dead.shape} do not fit {n} taxels")
    if not np.all(np.isfinite(baseline)) or not np.all((gain > 0) | dead[:, None]):
        raise ConfigurationError(f"tactile calibration {path}: non-finite baseline or non-positive "
                                 f"counts_per_newton on a live taxel")
    return TactileCalibration(baseline=baseline, counts_per_newton=gain, dead=dead)
