import numpy as np
import pytest

from handsdk.interfaces import HandState, Observation
from handsdk.skills.base import DoneReason, task_parameter
from handsdk.skills.interpolation import InterpolationSkill
from handsdk.skills.postures import load_postures

POSTURES = load_postures("sphere_40")


def obs(t: float) -> Observation:
    return Observation(t, HandState(t, "hand", POSTURES.start, np.zeros(16)))


def run(skill, task):
    skill.reset(obs(0.0), task)
    targets = []
    while not skill.done:
        targets.append(skill.step(obs(len(targets) * 0.01)).positions)
    return np.array(targets)


def test_moves_from_start_to_goal_then_says_done():
    skill = InterpolationSkill(POSTURES, period=0.01, hold=0.2)
    targets = run(skill, "twist")
    np.testing.assert_allclose(targets[0], POSTURES.start, atol=0.01)
    np.testing.assert_allclose(targets[-1], POSTURES.goal(-1.0))
    assert skill.info.reason is DoneReason.GOAL_REACHED and skill.info.progress == 1.0
    assert len(targets) == pytest.approx((POSTURES.duration + 0.2) / 0.01, abs=1)


def test_task_parameter_blends_the_goals():
    skill = InterpolationSkill(POSTURES, hold=0.0)
    mid = run(skill, 0.0)[-1]
    np.testing.assert_allclose(mid, (POSTURES.goal(-1.0) + POSTURES.goal(1.0)) / 2)


@pytest.mark.parametrize("bad", ["spin", 1.5, -2])
def test_bad_tasks_are_refused(bad):
    with pytest.raises(ValueError):
        task_parameter(bad)
