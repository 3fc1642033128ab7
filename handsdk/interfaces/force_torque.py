"""The ``ForceTorque`` role: a 6-axis wrench in the sensor frame."""

from __future__ import annotations

from abc import abstractmethod
from typing import ClassVar

import numpy as np

from handsdk.interfaces.device import Device
from handsdk.interfaces.errors import ProtocolError
from handsdk.interfaces.samples import Wrench, stamped


class ForceTorque(Device):
    """A 6-axis force/torque sensor. ``tare()`` removes the unloaded bias."""

    role: ClassVar[str] = "force_torque"
    _bias: np.ndarray | None = None

    def read(self) -> Wrench:
        """The newest wrench (N, N*m in the sensor frame), bias removed, with its age."""
        self._require_connected()
        wrench = self._read()
        if wrench.force.shape != (3,) or wrench.torque.shape != (3,):
            raise ProtocolError(f"{self.label} returned a wrench of the wrong shape")
        if self._bias is not None:
            wrench = Wrench(wrench.timestamp, wrench.source, wrench.force - self._bias[:3],
                            wrench.torque - self._bias[3:], wrench.frame)
        return stamped(wrench, self.clock.now())

    def tare(self, n_samples: int = 20) -> np.ndarray:
        """Average ``n_samples`` unloaded readings as the bias; returns it as (6,)."""
        self._require_connected()
        self._bias = None
        self._bias = np.mean([self._read().vector for _ in range(max(1, n_samples))], axis=0)
        return np.array(self._bias)

    @abstractmethod
    def _read(self) -> Wrench:
        """Newest raw wrench from the backend."""
