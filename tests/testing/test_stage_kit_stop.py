"""The stage kit's stop checks: a stage that takes time to move passes them, and a stage whose
``stop()`` or ``close()`` does not halt it fails the right one."""

from __future__ import annotations

from typing import ClassVar

import numpy as np
import pytest

from handsdk.interfaces import Device, DeviceTimeoutError, StageState, State
from handsdk.testing.fakes import FakeStage, ManualClock
from handsdk.testing.stage import (
    CHECKS,
    ConformanceError,
    check_close_stops_a_move,
    check_stage,
    check_stop_halts_a_move,
)


class MovingStage(FakeStage):
    """Moves in a straight line at its spec's max_speed on a manual clock."""

    backend: ClassVar[str] = "moving_fake"

    def __init__(self, clock: ManualClock) -> None:
        super().__init__(clock=clock)
        self._from, self._to, self._t0 = np.zeros(3), np.zeros(3), 0.0

    def _here(self) -> np.ndarray:
        distance = float(np.linalg.norm(self._to - self._from))
        if distance == 0.0:
            return self._to.copy()
        fraction = min(1.0, (self.clock.now() - self._t0) * self.spec.max_speed / distance)
        return self._from + fraction * (self._to - self._from)

    def _state_now(self) -> StageState:
        here = self._here()
        return StageState(self.clock.now(), self.name, here, bool(np.allclose(here, self._to)), self._homed)

    def _go(self, target: np.ndarray) -> None:
        self._from, self._to, self._t0 = self._here(), np.array(target), self.clock.now()

    def _home(self) -> None:
        self._go(np.zeros(3))
        self._homed = True

    def _move_to(self, position: np.ndarray) -> None:
        self._go(position)

    def _stop(self) -> None:
        self._go(self._here())

    def _wait(self, seconds: float) -> None:
        self.clock.tick()  # type: ignore[attr-defined]


class IgnoresStop(MovingStage):
    def _stop(self) -> None:
        pass


class StopsOnlyWhenAskedToStop(MovingStage):
    """``stop()`` works; ``close()`` lets go without stopping."""

    def close(self) -> None:
        Device.close(self)


def _factory(cls: type[MovingStage]) -> tuple[object, object]:
    clock = ManualClock()
    return (lambda: cls(clock)), clock.tick


def test_a_stage_that_takes_time_passes_every_check():
    make, tick = _factory(MovingStage)
    assert len(check_stage(make, advance=tick)) == len(CHECKS)  # type: ignore[arg-type]
    make, _ = _factory(MovingStage)
    assert len(check_stage(make)) == len(CHECKS)  # type: ignore[arg-type]  # waiting via wait_idle


@pytest.mark.parametrize("cls, check", [
    (IgnoresStop, check_stop_halts_a_move),
    (StopsOnlyWhenAskedToStop, check_close_stops_a_move),
])
def test_each_stop_check_catches_its_fake(cls, check):
    make, tick = _factory(cls)
    with pytest.raises(ConformanceError, match=check.__name__):
        check(make, advance=tick)


def test_stop_is_allowed_before_activate_and_close_stops():
    clock = ManualClock()
    with MovingStage(clock) as stage:
        stage.stop()  # connected, not active: stopping is always allowed
        stage.activate()
        stage.move_to([0.01, 0.0, 0.0], wait=False)
        clock.tick()
        stage.close()
        for _ in range(500):
            clock.tick()
        stage.connect()
        assert stage.read().is_idle and stage.position()[0] < 0.01


class CannotStop(FakeStage):
    def _stop(self) -> None:
        raise DeviceTimeoutError("the port is gone")


def test_close_releases_the_stage_even_when_stopping_fails_and_says_so():
    stage = CannotStop().connect()
    with pytest.raises(DeviceTimeoutError, match="port is gone"):
        stage.close()
    assert stage.state is State.CLOSED
    stage.close()  # closing again is quiet
