"""check_stage: passes on good backends, and each check catches its broken fake."""

from __future__ import annotations

from typing import ClassVar

import numpy as np
import pytest

from handsdk.interfaces import StageSpec, StageState
from handsdk.interfaces.specs import frozen_array
from handsdk.testing.fakes import FakeStage
from handsdk.testing.stage import CHECKS, ConformanceError, check_stage


class _Broken(FakeStage):
    backend: ClassVar[str] = "broken"


class CoarseSpec(_Broken):
    @property
    def spec(self) -> StageSpec:
        return StageSpec(frozen_array([-0.02] * 3), frozen_array([0.02] * 3), 1e-3, 0.01)


class MovesWhenInactive(_Broken):
    def _require_active(self) -> None:
        pass


class NeverHomed(_Broken):
    def _state_now(self) -> StageState:
        return StageState(self.clock.now(), self.name, self._p, True, False)


class MissesTarget(_Broken):
    def _move_to(self, position: np.ndarray) -> None:
        self._p = np.array(position) * 0.5


class MovesOnRefusal(_Broken):
    def _checked(self, position):  # the safety layer let through and nudges the stage
        self._p = self._p + 0.001
        return super()._checked(position)


class WrongSource(_Broken):
    def _state_now(self) -> StageState:
        return StageState(self.clock.now(), "elsewhere", self._p, True, self._homed)


@pytest.mark.parametrize("cls, check", [
    (CoarseSpec, "check_spec_is_sane"),
    (MovesWhenInactive, "check_move_before_activate_raises"),
    (NeverHomed, "check_home_makes_it_homed_and_idle"),
    (MissesTarget, "check_move_to_reaches_the_target"),
    (MovesOnRefusal, "check_limits_refuse_and_nothing_moves"),
    (WrongSource, "check_state_is_stamped"),
])
def test_each_check_catches_its_fake(cls, check):
    with pytest.raises(ConformanceError, match=check):
        check_stage(cls)


def test_good_fake_passes_with_and_without_advance():
    assert len(check_stage(FakeStage)) == len(CHECKS)
    ticks = []
    assert len(check_stage(FakeStage, advance=lambda: ticks.append(1))) == len(CHECKS)


def test_sim_stage_passes():
    world_module = pytest.importorskip("handsdk.sim.world")
    from handsdk.sim.backends import MujocoStage
    from handsdk.sim.config import SimConfig

    world = world_module.World(SimConfig())
    check_stage(lambda: MujocoStage("stage", world), advance=world.step_control)
