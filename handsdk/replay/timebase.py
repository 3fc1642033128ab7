"""Recorded time: the clock and timebase of a replay rig.

``now()`` is the recorded time of the current step; ``tick()`` moves to the next step. After the
last step time goes on in whole control periods (so timeouts still expire) while every device
keeps serving its last sample; ``is_finished`` then says so.

>>> import numpy as np
>>> tb = ReplayTimebase(np.array([0.0, 0.01, 0.02]))
>>> tb.tick(0.01); tb.now()
0.01
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt


class ReplayTimebase:
    """Follows the recorded step timestamps (s)."""

    def __init__(self, step_times: npt.NDArray[np.float64]) -> None:
        if step_times.size == 0:
            raise ValueError("a replay needs at least one recorded step")
        self._times = np.asarray(step_times, dtype=np.float64)
        self._k = 0
        self._overrun = 0.0  # s of time past the last recorded step

    @property
    def step(self) -> int:
        """Index of the current recorded step (the last one once finished)."""
        return self._k

    @property
    def n_steps(self) -> int:
        return int(self._times.size)

    @property
    def is_finished(self) -> bool:
        """Ticked past the last recorded step."""
        return self._overrun > 0.0

    def now(self) -> float:
        return float(self._times[self._k]) + self._overrun

    def tick(self, period: float) -> None:
        if self._k + 1 < self._times.size:
            self._k += 1
        else:
            self._overrun += period

    def advance(self, seconds: float) -> None:
        """Let ``seconds`` of recorded time pass (a stage waiting for its move)."""
        target = self.now() + seconds
        while self.now() < target - 1e-12:
            self.tick(seconds)

    def rewind(self) -> None:
        self._k, self._overrun = 0, 0.0
