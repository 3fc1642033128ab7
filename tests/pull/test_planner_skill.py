"""The planner searches the 3^7 successors through the forward model and keeps to what the
evaluator calls stable; the Pull skill follows its plan, re-plans when the touch departs from
the prediction, and holds the motors it does not plan."""

from __future__ import annotations

import numpy as np
import pytest

from handsdk.hands import twendy_one as t1
from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.samples import HandState, Observation, Wrench
from handsdk.pull.forward_model import ForwardModel, Scaling, TouchNet, motor_range
from handsdk.pull.planner import MOVES, Planner
from handsdk.skills.base import DoneReason
from handsdk.skills.pull import Pull

ACTIVE = list(t1.ACTIVE_MOTORS)
START = t1.HOME[ACTIVE].copy()
GOAL = START + np.array([0.0, 0.1, -0.08, 0.05, 0.0, 0.12, -0.03])


def _unchanging_model() -> ForwardModel:
    """A forward model that predicts an unchanged touch state (the untrained network)."""
    lo, hi = motor_range()
    return ForwardModel(TouchNet(16), Scaling(lo, hi, np.full(14, -5.0), np.full(14, 5.0)))


def _band(motors: np.ndarray, touch: np.ndarray) -> np.ndarray:
    """Stable only with index MP2 within 0.015 rad of the start."""
    return np.asarray(np.abs(motors[:, 0] - START[0]) <= 0.015)


def _off_line(plan_motors: np.ndarray) -> float:
    d = GOAL - START
    t = np.clip((plan_motors - START) @ d / (d @ d), 0, 1)
    return float(np.max(np.linalg.norm(plan_motors - (START + t[:, None] * d), axis=1)))


def test_greedy_search_walks_to_the_target_one_step_per_joint_at_a_time() -> None:
    shortest = int(np.ceil(np.max(np.abs(GOAL - START)) / 0.01 - 1e-9)) - 1
    straight = Planner(_unchanging_model(), lambda q, h: np.ones(len(q), dtype=bool), step=0.01, lead=1e6)
    fastest = straight.plan(START, np.zeros(14), GOAL)
    assert fastest.reached and fastest.blocked == 0 and len(fastest.motors) - 1 == shortest
    planner = Planner(_unchanging_model(), lambda q, h: np.ones(len(q), dtype=bool), step=0.01)
    plan = planner.plan(START, np.zeros(14), GOAL)
    assert plan.reached and shortest <= len(plan.motors) - 1 <= 2 * shortest
    assert np.all(np.abs(np.diff(plan.motors, axis=0)) <= 0.01 + 1e-12)
    assert _off_line(plan.motors) < _off_line(fastest.motors)  # it keeps nearer interpolation's line
    assert len(MOVES) == 3**7


@pytest.mark.parametrize("beam", [1, 4])
def test_the_plan_keeps_to_states_the_evaluator_calls_stable(beam: int) -> None:
    goal = GOAL.copy()
    goal[0] = START[0] + 0.05  # the target itself lies outside the stable band
    planner = Planner(_unchanging_model(), _band, step=0.01, beam=beam, max_steps=40)
    plan = planner.plan(START, np.zeros(14), goal)
    assert not plan.reached
    assert np.all(_band(plan.motors, plan.touch))
    assert np.max(np.abs(plan.motors[-1][1:] - goal[1:])) <= 0.01 + 1e-9  # all else reached
    nxt, _, found = planner.next_state(plan.motors[-1], plan.touch[-1], goal)
    assert found and _band(nxt[None], np.zeros((1, 14)))[0]


def test_the_planner_refuses_bad_settings() -> None:
    with pytest.raises(ConfigurationError):
        Planner(_unchanging_model(), _band, step=0.0)


def _observation(motors13: np.ndarray, force: float = 0.0, t: float = 0.0) -> Observation:
    hand = HandState(t, "hand", motors13, np.zeros(13), spring_displacements=np.zeros(6))
    wrenches = {f: Wrench(t, f, np.array([0.0, 0.0, force]), np.zeros(3)) for f in ("index", "thumb")}
    return Observation(t, hand, {}, wrenches)


@pytest.mark.parametrize("mode", ["replan", "online"])
def test_pull_follows_the_plan_to_the_target_and_holds_the_other_motors(mode: str) -> None:
    planner = Planner(_unchanging_model(), lambda q, h: np.ones(len(q), dtype=bool), step=0.01)
    skill = Pull(planner, GOAL, mode=mode, hold=0.05)  # type: ignore[arg-type]
    motors = t1.HOME.copy()
    skill.reset(_observation(motors))
    for k in range(100):
        target = skill.step(_observation(motors, t=0.01 * k)).positions
        others = [i for i in range(13) if i not in ACTIVE]
        np.testing.assert_array_equal(target[others], t1.HOME[others])
        motors = np.array(target)
        if skill.done:
            break
    assert skill.info.reason is DoneReason.GOAL_REACHED and skill.info.progress == pytest.approx(1.0, abs=0.1)
    assert np.max(np.abs(motors[ACTIVE] - GOAL)) <= 0.01 + 1e-9
    assert skill.replans == 0


def test_pull_replans_when_the_measured_touch_departs_from_the_prediction() -> None:
    planner = Planner(_unchanging_model(), lambda q, h: np.ones(len(q), dtype=bool), step=0.01)
    skill = Pull(planner, GOAL, replan_tolerance=0.1, replan_interval=1)
    skill.reset(_observation(t1.HOME))
    skill.step(_observation(t1.HOME, force=0.0))
    assert skill.replans == 0
    skill.step(_observation(t1.HOME, force=2.0))  # 2 N where none was predicted: 0.4 scaled
    assert skill.replans == 1
    with pytest.raises(ConfigurationError, match="springs|F/T"):
        skill.reset(Observation(0.0, HandState(0.0, "hand", t1.HOME, np.zeros(13)), {}, {}))
