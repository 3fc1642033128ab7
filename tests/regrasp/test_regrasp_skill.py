"""The Regrasp skill with the package's pretrained network: on the MuJoCo backend and in the loop
over the twendy-bridge driver against its emulator."""

from __future__ import annotations

import numpy as np
import pytest

from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.samples import HandState, Observation
from handsdk.regrasp.bridge import run_bridge_trial
from handsdk.regrasp.evaluation import Trial, run_trial
from handsdk.regrasp.policy import RegraspPolicy
from handsdk.regrasp.size import GraspSizeEstimator
from handsdk.sim.tasks.twendy_regrasp import RegraspPostures
from handsdk.skills.base import DoneReason, Skill
from handsdk.skills.regrasp import WEIGHTS, Regrasp


@pytest.fixture(scope="module")
def skill() -> Regrasp:
    return Regrasp(RegraspPolicy.load(WEIGHTS), GraspSizeEstimator())


def test_the_shipped_network_turns_the_fingertips_and_reads_the_size(skill: Regrasp) -> None:
    def make(trial: Trial, postures: RegraspPostures) -> Skill:
        return skill

    result = run_trial(Trial("sphere", 0.04, (0.0, 0.0, 0.0)), make)
    assert abs(result.estimated_size - 0.04) < 0.005
    assert result.held
    assert result.turn_end_deg > 45.0  # from a near-vertical start (about 6 deg) towards horizontal
    assert skill.info.reason in (DoneReason.GOAL_REACHED, DoneReason.TIMEOUT)


def test_reset_needs_a_twendy_reading(skill: Regrasp) -> None:
    with pytest.raises(ConfigurationError):
        skill.reset(Observation(0.0, HandState(0.0, "hand", np.zeros(16), np.zeros(16))))


def test_the_skill_runs_in_the_loop_over_the_bridge(skill: Regrasp) -> None:
    _, held, turn, steps = run_bridge_trial(Trial("sphere", 0.04, (0.0, 0.0, 0.0)), skill)
    assert steps > 100 and held
    assert turn > 45.0
