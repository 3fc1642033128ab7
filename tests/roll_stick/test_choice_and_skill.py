"""Action choice, the heat map, the gradient refinement, the beam planner and the RollStick skill,
on an ensemble trained on a known synthetic dynamics (y moves 20 mm per rad of action joint 0;
the grasp fails when action joint 1 is above 0.35 rad)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.samples import HandState, Observation
from handsdk.roll_stick.choice import ActionChooser, heat_map
from handsdk.roll_stick.data import Transitions
from handsdk.roll_stick.model import DynamicsEnsemble
from handsdk.roll_stick.planner import BeamPlanner
from handsdk.skills.base import DoneReason
from handsdk.skills.roll_stick import GraspLostError, RollGoal, RollStick
from handsdk.tactile.digit_contact import DigitContact

GRID = np.array([[a0, a1, 0, 0, 0, 0, 0] for a0 in np.linspace(-0.45, 0.45, 10) for a1 in (-0.2, 0.0, 0.45)])
STATE = np.array([1.5, 0.0, 2.0, 0.0])
ANGLES = np.zeros(8)


@pytest.fixture(scope="module")
def chooser(trained: tuple[DynamicsEnsemble, Transitions]) -> ActionChooser:
    return ActionChooser(trained[0], GRID, grasp_strength=1.0)


def test_actions_that_risk_the_grasp_are_removed(chooser: ActionChooser) -> None:
    evaluation = chooser.evaluate(STATE, ANGLES)
    risky = GRID[:, 1] > 0.35
    assert evaluation.safe[~risky].mean() > 0.8 and evaluation.safe[risky].mean() < 0.2


def test_the_heat_map_peaks_at_one_on_a_safe_prediction(chooser: ActionChooser) -> None:
    evaluation = chooser.evaluate(STATE, ANGLES)
    grid, xs, ys = heat_map(evaluation)
    assert grid.max() == pytest.approx(1.0) and grid.min() >= 0.0
    iy, ix = np.unravel_index(np.argmax(grid), grid.shape)
    best = chooser.at_ratio(evaluation, 1.0)
    mean = evaluation.prediction.mean[best].numpy()
    assert abs(xs[ix] - mean[1]) < 0.2 and abs(ys[iy] - mean[2]) < 0.2
    low = chooser.at_ratio(evaluation, 0.4)
    peaks = evaluation.peak_density()
    assert peaks[low] <= peaks[best]


def test_towards_the_centre_picks_the_action_that_rolls_back(chooser: ActionChooser) -> None:
    evaluation = chooser.evaluate(STATE, ANGLES)  # y = 2 mm: a0 = -0.1 rad brings it to 0
    k = chooser.towards(evaluation, (0.0, 0.0))
    assert GRID[k, 0] == pytest.approx(-0.05, abs=0.06) and GRID[k, 1] <= 0.35


def test_the_gradient_refinement_lowers_the_predicted_distance(chooser: ActionChooser) -> None:
    start = GRID[15]
    refined = chooser.refine(STATE, ANGLES, start, (0.0, 0.0), iterations=100, lr=5e-3)

    def distance(action: np.ndarray) -> float:
        return float(torch.linalg.vector_norm(chooser.predict(STATE, ANGLES, action[None]).mean[0, 1:3]))

    assert distance(refined) < distance(start)


def test_the_planner_plans_a_safe_first_move(chooser: ActionChooser) -> None:
    k, cost = BeamPlanner(chooser).plan(STATE, ANGLES, (0.0, 0.0))
    assert GRID[k, 1] <= 0.35 and np.isfinite(cost)


def test_the_planner_refuses_a_torque_model() -> None:
    torque_model = DynamicsEnsemble(28, torques=True, members=2)
    with pytest.raises(ConfigurationError, match="without torque"):
        BeamPlanner(ActionChooser(torque_model, GRID, 1.0))


def contact(y: float, strength: float = 1.5) -> DigitContact:
    return DigitContact(strength, 0.0, y, 0.0, 500, 3.0, 1.0, strength >= 1.0)


def observation() -> Observation:
    return Observation(0.0, HandState(0.0, "test", np.zeros(16), np.zeros(16)))


def test_the_skill_is_done_at_the_goal_and_moves_otherwise(chooser: ActionChooser) -> None:
    readings = iter([contact(2.0), contact(0.1)])
    skill = RollStick(chooser, lambda: next(readings), mode="one-step", hold_steps=4)
    skill.reset(observation(), RollGoal(0.0, 0.0))
    first = skill.step(observation()).positions
    assert not skill.done and first.shape == (16,)
    for _ in range(3):
        target = skill.step(observation()).positions
    assert np.any(np.abs(target) > 0)  # towards the chosen posture
    skill.step(observation())
    assert skill.done and skill.info.reason is DoneReason.GOAL_REACHED


def test_the_skill_times_out_and_checks_its_inputs(chooser: ActionChooser) -> None:
    skill = RollStick(chooser, lambda: contact(4.0), mode="one-step", hold_steps=2, max_moves=1)
    skill.reset(observation())
    for _ in range(4):
        skill.step(observation())
    assert skill.info.reason is DoneReason.TIMEOUT
    with pytest.raises(ConfigurationError, match="RollGoal"):
        skill.reset(observation(), "twist")
    with pytest.raises(ConfigurationError, match="mode"):
        RollStick(chooser, lambda: contact(0.0), mode="fast")
    weak = RollStick(chooser, lambda: contact(2.0, strength=0.5))
    weak.reset(observation())
    with pytest.raises(GraspLostError, match="no grasp"):
        weak.step(observation())


def test_the_shipped_skill_rolls_the_stick_to_the_centre_in_mujoco() -> None:
    from handsdk.roll_stick.data import put_back
    from handsdk.roll_stick.evaluation import run_skill
    from handsdk.roll_stick.scene import RollScene
    from handsdk.roll_stick.weights import read_dynamics_card, shipped_dynamics_path

    scene = RollScene("stick")
    actions = read_dynamics_card(shipped_dynamics_path()).action_array()
    start = put_back(scene, actions, np.random.default_rng(6))  # a start 2 mm off the centre
    skill = RollStick.pretrained(lambda: scene.read().contact, mode="one-step", max_moves=6)
    reason, end = run_skill(scene, skill, RollGoal(0.0, 0.0))
    assert abs(start.contact.y) > 1.5
    assert reason is DoneReason.GOAL_REACHED and skill.error_mm(end.contact) <= 0.3
    x, y = scene.object_in_gel()
    assert np.hypot(x, y) < 0.5  # the ground truth agrees (mm)
    scene.close()
