"""Slow drift tracking: follow the no-load baseline while nothing presses on a taxel.

Hall-effect taxels drift with temperature (Tomo et al., Sensors 2016 16(4):491), and XELA's
websocket carries no temperature (reference/tactile.md 4.6), so the baseline is re-estimated from
the readings themselves: a taxel axis whose reading stays within ``contact_threshold`` counts of
its baseline is taken as unloaded, and its baseline follows the reading through a first-order
low-pass of time constant ``time_constant`` s. Loaded taxels keep their baseline, so a held grasp
is not tared away.

>>> import numpy as np
>>> tracker = DriftTracker(np.zeros((1, 3)), time_constant=1.0, contact_threshold=50.0)
>>> _ = tracker.update(np.array([[10.0, 10.0, 500.0]]), dt=1.0)
>>> tracker.baseline.round(2).tolist()   # x, y drift followed; z is loaded and kept
[[6.32, 6.32, 0.0]]
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.samples import FloatArray
from handsdk.interfaces.tactile import TactileCalibration


class DriftTracker:
    """Tracks a (n_taxels, 3) baseline in counts.

    Args:
        baseline: (n_taxels, 3) counts, the starting baseline (from ``tare()``).
        time_constant: s; drift slower than this is followed, contact faster than it is not.
        contact_threshold: counts; a deviation above it means load, and freezes that axis.
    """

    def __init__(self, baseline: npt.ArrayLike, time_constant: float = 30.0, contact_threshold: float = 200.0) -> None:
        if time_constant <= 0 or contact_threshold <= 0:
            raise ConfigurationError("time_constant and contact_threshold must be positive")
        self.baseline: FloatArray = np.array(baseline, dtype=np.float64)
        self.time_constant = time_constant
        self.contact_threshold = contact_threshold

    @classmethod
    def from_calibration(cls, calibration: TactileCalibration, **kwargs: float) -> DriftTracker:
        return cls(calibration.baseline, **kwargs)

    def update(self, counts: npt.ArrayLike, dt: float) -> npt.NDArray[np.bool_]:
        """Take one reading ``dt`` s after the previous; returns the (n_taxels, 3) unloaded mask."""
        reading = np.asarray(counts, dtype=np.float64)
        if reading.shape != self.baseline.shape:
            raise ConfigurationError(f"counts {reading.shape} do not match the baseline {self.baseline.shape}")
        unloaded = np.abs(reading - self.baseline) < self.contact_threshold
        alpha = 1.0 - np.exp(-max(dt, 0.0) / self.time_constant)
        self.baseline = np.where(unloaded, self.baseline + alpha * (reading - self.baseline), self.baseline)
        return unloaded

    def apply_to(self, calibration: TactileCalibration) -> None:
        """Write the tracked baseline into ``calibration`` (what ``TactileArray.read()`` uses)."""
        calibration.baseline = self.baseline.copy()
