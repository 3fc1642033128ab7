import numpy as np
import pytest

from handsdk.interfaces import HandState, Observation
from handsdk.interfaces.errors import ConfigurationError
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


def test_translate_postures_share_the_start_and_hold_one_goal():
    twist_push, translate = load_postures("sphere_40"), load_postures("sphere_40_translate")
    np.testing.assert_array_equal(translate.start, twist_push.start)
    np.testing.assert_array_equal(translate.pregrasp, twist_push.pregrasp)
    assert list(translate.goals) == [0.0] and translate.translate and not twist_push.translate
    with pytest.raises(ConfigurationError, match="load 'sphere_40_translate'"):
        InterpolationSkill(twist_push).reset(obs(0.0), "translate")
    with pytest.raises(ConfigurationError, match="load 'sphere_40'"):
        InterpolationSkill(translate).reset(obs(0.0), "push")


def test_interpolated_translate_moves_the_object_sideways():
    from handsdk.config import seed_rig_config
    from handsdk.rig import Rig
    from handsdk.sim.tasks import run_episode, world_of

    postures = load_postures("sphere_40_translate")
    with Rig.from_config(seed_rig_config()) as rig:
        world = world_of(rig)
        start_positions = []
        outcome = run_episode(rig, InterpolationSkill(postures), postures, "translate",
                              on_start=lambda obs: start_positions.append(world.object_position().copy()))
        moved = world.object_position() - start_positions[0]
    assert outcome.success, outcome.reason
    assert abs(moved[1]) > 0.005 > abs(moved[2])  # sideways, not up or down
