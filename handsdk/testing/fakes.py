"""In-memory devices with no physics, for doctests and for users' own unit tests.

They obey the interfaces exactly (lifecycle, validation, safety) so code written against them runs
unchanged on a real backend.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from handsdk.hands.allegro import HOME, allegro_spec
from handsdk.interfaces import (
    ForceTorque,
    Hand,
    HandState,
    JointTarget,
    RawTactile,
    Stage,
    StageSpec,
    StageState,
    TactileArray,
    Wrench,
)
from handsdk.interfaces.specs import frozen_array
from handsdk.layouts import load_layout


class ManualClock:
    """A clock that moves only when ticked (``step`` s a tick): deterministic time for tests."""

    def __init__(self, step: float = 0.01) -> None:
        self.t = 0.0
        self.step = step

    def now(self) -> float:
        return self.t

    def tick(self) -> None:
        self.t += self.step


class FakeHand(Hand):
    """A hand whose joints jump to each target."""

    backend: ClassVar[str] = "fake"

    def __init__(self, name: str = "hand", **kwargs: Any) -> None:
        super().__init__(name, allegro_spec(), **kwargs)
        self._q = np.array(HOME)

    def _read(self) -> HandState:
        return HandState(self.clock.now(), self.name, self._q, np.zeros_like(self._q))

    def _send(self, target: JointTarget) -> JointTarget:
        self._q = np.array(target.positions)
        return target


class FakeTactileArray(TactileArray):
    """A tactile array at rest (counts = the layout's rest counts)."""

    backend: ClassVar[str] = "fake"

    def __init__(self, name: str = "index", layout: str = "seed_fingertip_24", **kwargs: Any) -> None:
        super().__init__(name, load_layout(layout), **kwargs)

    def _read(self) -> RawTactile:
        counts = np.tile(self.layout.rest_counts, (self.layout.n_taxels, 1))
        return RawTactile(self.clock.now(), counts)


class FakeForceTorque(ForceTorque):
    """An F/T sensor reading zero."""

    backend: ClassVar[str] = "fake"

    def _read(self) -> Wrench:
        return Wrench(self.clock.now(), self.name, np.zeros(3), np.zeros(3))


class FakeStage(Stage):
    """A stage that arrives instantly."""

    backend: ClassVar[str] = "fake"

    def __init__(self, name: str = "stage", **kwargs: Any) -> None:
        spec = StageSpec(frozen_array([-0.02] * 3), frozen_array([0.02] * 3), 1e-4, 0.01)
        super().__init__(name, spec, **kwargs)
        self._p = np.zeros(3)
        self._homed = False

    def _state_now(self) -> StageState:
        return StageState(self.clock.now(), self.name, self._p, True, self._homed)

    def _home(self) -> None:
        self._p = np.zeros(3)
        self._homed = True

    def _move_to(self, position: np.ndarray) -> None:
        self._p = np.array(position)

    def _stop(self) -> None:
        """Nothing to halt: moves arrive instantly."""
