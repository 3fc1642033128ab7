"""The ``TactileArray`` role: a grid of tri-axial taxels, in counts and in newtons.

Backends deliver raw counts (``_read()``); this base class turns them into newtons with the
array's calibration (baseline from ``tare()``, counts per newton per taxel and axis, dead-taxel
mask), so every backend converts the same way.
"""

from __future__ import annotations

from abc import abstractmethod
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import numpy as np

from handsdk.interfaces.device import Clock, Device
from handsdk.interfaces.errors import ConfigurationError, ProtocolError
from handsdk.interfaces.layout import TactileLayout
from handsdk.interfaces.samples import FloatArray, TactileFrame


class RawTactile(NamedTuple):
    """What a backend returns: when, the raw counts (n_taxels, 3), forces in N if the device
    calibrates them itself (XELA's ``"calibrated"`` field), else None, and the device's own
    timestamp of the reading if it sends one."""

    timestamp: float
    counts: FloatArray
    forces: FloatArray | None = None
    device_time: float | None = None


@dataclass
class TactileCalibration:
    """Counts -> newtons: ``(counts - baseline) / counts_per_newton``, zero where dead.

    Attributes:
        baseline: (n_taxels, 3) counts at no load (from ``tare()``; the layout's rest counts before).
        counts_per_newton: (n_taxels, 3).
        dead: (n_taxels,) bool, taxels whose output is ignored.
    """

    baseline: FloatArray
    counts_per_newton: FloatArray
    dead: np.ndarray

    @classmethod
    def nominal(cls, layout: TactileLayout) -> TactileCalibration:
        n = layout.n_taxels
        return cls(
            baseline=np.tile(layout.rest_counts, (n, 1)).astype(np.float64),
            counts_per_newton=np.tile(layout.counts_per_newton, (n, 1)).astype(np.float64),
            dead=np.zeros(n, dtype=bool),
        )

    def to_newtons(self, counts: FloatArray) -> FloatArray:
        forces = (counts - self.baseline) / self.counts_per_newton
        if self.dead.any():
            forces[self.dead] = 0.0
        return forces


class TactileArray(Device):
    """An array of tri-axial taxels (uSkin module, simulated fingertip, replayed recording).

    Frames give x and y shear and z normal in each taxel's frame, in counts and in newtons.
    """

    role: ClassVar[str] = "tactile"

    def __init__(self, name: str, layout: TactileLayout, clock: Clock | None = None) -> None:
        super().__init__(name, clock)
        self._layout = layout
        self.calibration = TactileCalibration.nominal(layout)

    @property
    def layout(self) -> TactileLayout:
        return self._layout

    def read(self) -> TactileFrame:
        """The newest frame, with its age."""
        self._require_connected()
        raw = self._read()
        expected = (self._layout.n_taxels, 3)
        if raw.counts.shape != expected:
            raise ProtocolError(f"{self.label} returned counts {raw.counts.shape}, expected {expected}")
        counts = np.asarray(raw.counts, dtype=np.float64)
        forces = raw.forces
        if forces is None:
            forces = self.calibration.to_newtons(counts)
            forces.setflags(write=False)  # a fresh array: the frame keeps it rather than a copy
        return TactileFrame(
            timestamp=raw.timestamp,
            source=self.name,
            counts=counts,
            forces=forces,
            layout=self._layout.name,
            age=max(0.0, self.clock.now() - raw.timestamp),
            device_time=raw.device_time,
        )

    def tare(self, n_samples: int = 20) -> FloatArray:
        """Take the mean of ``n_samples`` unloaded frames as the baseline; returns it (n_taxels, 3).

        Call it with nothing touching the array.
        """
        self._require_connected()
        if n_samples < 1:
            raise ConfigurationError("tare needs at least one sample")
        total = np.zeros((self._layout.n_taxels, 3))
        for _ in range(n_samples):
            total += self._read().counts
            self._wait_next()
        self.calibration.baseline = total / n_samples
        return self.calibration.baseline.copy()

    def _wait_next(self) -> None:
        """Wait until the backend has a new frame (hardware: its period; sim: nothing)."""

    @abstractmethod
    def _read(self) -> RawTactile:
        """Newest raw counts from the backend."""
