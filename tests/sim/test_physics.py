"""Physics sanity of the seeds' scene: the motions work when centred, the grasp is real (opening
drops the object), and interpolation control gets worse as the object starts further off-centre,
as the seeds report for the real hands. If it did not, the contact model would be too forgiving
for learned controllers to mean anything."""

import numpy as np
import pytest

from handsdk.config import seed_rig_config
from handsdk.interfaces import JointTarget
from handsdk.rig import Rig
from handsdk.sim.tasks import place_and_grasp, run_episode, world_of
from handsdk.skills.interpolation import InterpolationSkill
from handsdk.skills.postures import load_postures

POSTURES = load_postures("sphere_40")
STEP = 2.5e-3  # the seeds' grid (seed 002 Fig. 6)


@pytest.fixture(scope="module")
def rig():
    with Rig.from_config(seed_rig_config()) as rig:
        yield rig


@pytest.mark.parametrize("task", ["twist", "push"])
def test_centred_motion_succeeds(rig, task):
    outcome = run_episode(rig, InterpolationSkill(POSTURES), POSTURES, task)
    assert outcome.success, outcome.reason


def test_opening_the_fingers_drops_the_object(rig):
    world = world_of(rig)
    place_and_grasp(rig, POSTURES, (0.0, 0.0, 0.0))
    assert not world.is_dropped()
    for _ in range(100):
        rig.hand.command(JointTarget(POSTURES.pregrasp))
        rig.tick()
    assert world.is_dropped()


def test_without_the_stage_or_the_fingers_nothing_holds_it(rig):
    world = world_of(rig)
    world.reset(POSTURES.pregrasp, object_position=world.stage_to_world([0, 0, 0]), holding=False)
    for _ in range(60):
        rig.tick()
    assert world.is_dropped()


def success_rate(rig, task, offsets):
    return np.mean([run_episode(rig, InterpolationSkill(POSTURES), POSTURES, task, (x, y, 0)).success
                    for x, y in offsets])


@pytest.mark.slow
def test_interpolation_success_falls_off_with_the_initial_offset(rig):
    near = [(x * STEP, y * STEP) for x in (-1, 0, 1) for y in (-1, 0, 1)]
    far = [(x * STEP, y * STEP) for x in (-2, -1, 0, 1, 2) for y in (-2, -1, 0, 1, 2)
           if max(abs(x), abs(y)) == 2]
    for task in ("twist", "push"):
        rate_near, rate_far = success_rate(rig, task, near), success_rate(rig, task, far)
        assert rate_near > rate_far, f"{task}: {rate_near:.2f} within 2.5 mm vs {rate_far:.2f} at 5 mm"
        assert rate_far <= 0.75, f"{task}: {rate_far:.0%} succeed from 5 mm off: too forgiving"
