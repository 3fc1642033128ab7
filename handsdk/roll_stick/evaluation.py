"""Seed 003's protocols in simulation: Tables 2 and 3, the angle test, pose regulation (Fig. 5),
and the beam planner against the one-step choice on the same start states.

Every protocol starts its runs from held-out start states: a random filtered posture and the
object put back at a random place and angle, drawn from ``seed`` (the data was collected with
another). Errors are between the ensemble's predicted mean and the Digit perception after the
move, as the seed measures them on its hardware.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from handsdk.interfaces.samples import HandState, Observation
from handsdk.roll_stick.choice import ActionChooser
from handsdk.roll_stick.data import held, put_back
from handsdk.roll_stick.model import angle_error
from handsdk.roll_stick.planner import BeamPlanner
from handsdk.roll_stick.scene import Reading, RollScene
from handsdk.skills.base import DoneReason
from handsdk.skills.roll_stick import RollGoal, RollStick

FloatArray = npt.NDArray[np.float64]

RATIOS = (1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4)  # seed 003 Tables 2 and 3
REGULATION_OFFSET = 0.006  # m, seed 003 Sec. 4.5: about 6 mm from the centre
EVAL_SEED = 1000  # start states apart from the data's (seed 0)


@dataclass
class RatioRow:
    ratio: float
    dx: list[float] = field(default_factory=list)
    dy: list[float] = field(default_factory=list)
    falls: int = 0  # the object left the fingers
    lost: int = 0  # still between them, but the grasp too weak or its contact not seen
    runs: int = 0

    def summary(self) -> dict[str, float]:
        def ms(v: list[float]) -> tuple[float, float]:
            return (float(np.mean(v)), float(np.std(v))) if v else (float("nan"), float("nan"))
        (x, xs), (y, ys) = ms(self.dx), ms(self.dy)
        return {"ratio": self.ratio, "x_mm": x, "x_std": xs, "y_mm": y, "y_std": ys,
                "falls": self.falls, "lost": self.lost, "runs": self.runs}


def _start(scene: RollScene, chooser: ActionChooser, rng: np.random.Generator) -> Reading:
    return put_back(scene, chooser.actions.numpy().astype(float), rng)


def ratio_test(scene: RollScene, chooser: ActionChooser, runs: int, ratios: tuple[float, ...] = RATIOS,
               seed: int = EVAL_SEED) -> list[dict[str, float]]:
    """Table 2 (Table 3 with another object's scene): per ratio, |predicted - perceived| x and
    y (mm, mean and std over held grasps), falls and lost grasps, ``runs`` runs each."""
    rng = np.random.default_rng(seed)
    rows = []
    for ratio in ratios:
        row = RatioRow(ratio)
        for _ in range(runs):
            before = _start(scene, chooser, rng)
            evaluation = chooser.evaluate(before.tactile(), before.hand.angles, before.hand.torques)
            k = chooser.at_ratio(evaluation, ratio)
            after = scene.apply(chooser.actions[k].numpy().astype(float))
            row.runs += 1
            if not held(after, chooser.grasp_strength):
                row.falls += after.fallen
                row.lost += not after.fallen
                continue
            mean = evaluation.prediction.mean[k].numpy()
            row.dx.append(abs(float(mean[1]) - after.contact.x))
            row.dy.append(abs(float(mean[2]) - after.contact.y))
        rows.append(row.summary())
    return rows


def angle_test(scene: RollScene, chooser: ActionChooser, runs: int, seed: int = EVAL_SEED) -> tuple[float, float]:
    """Seed 003 Sec. 4.3: the safe action with the least angle spread; |error| rad (mean, std)."""
    rng = np.random.default_rng(seed + 1)
    errors = []
    for _ in range(runs):
        before = _start(scene, chooser, rng)
        ev = chooser.evaluate(before.tactile(), before.hand.angles, before.hand.torques)
        spread = (ev.prediction.cov[:, 3, 3] + ev.prediction.cov[:, 4, 4]).numpy()
        spread[~ev.safe] = np.inf
        k = int(np.argmin(spread))
        after = scene.apply(chooser.actions[k].numpy().astype(float))
        if held(after, chooser.grasp_strength):
            errors.append(float(angle_error(float(ev.prediction.angle[k]), after.contact.angle)))
    return float(np.mean(errors)), float(np.std(errors))


def _distance(reading: Reading) -> float:
    return float(np.hypot(reading.contact.x, reading.contact.y))


def pose_regulation(scene: RollScene, chooser: ActionChooser, runs: int, steps: int = 5, refine: bool = False,
                    planner: BeamPlanner | None = None, seed: int = EVAL_SEED) -> dict[str, list[float]]:
    """Seed 003 Sec. 4.5: the object ~6 mm from the centre, ``steps`` moves towards it; per step
    the mean (over runs) perceived and predicted distance to the centre (mm), the final errors,
    the moves until within 0.3 mm (``steps + 1`` if never), the falls and the lost grasps (a
    run ends at either)."""
    rng = np.random.default_rng(seed + 2)
    actual = np.zeros((runs, steps + 1))
    predicted = np.zeros((runs, steps))
    reached = []
    falls = lost = 0
    actions = chooser.actions.numpy().astype(float)
    for r in range(runs):
        side = 1.0 if r % 2 == 0 else -1.0
        while True:
            reading = scene.place(actions[rng.integers(len(actions))], y=side * REGULATION_OFFSET,
                                  angle=rng.uniform(-0.2, 0.2))
            if held(reading, chooser.grasp_strength):
                break
        actual[r, 0] = _distance(reading)
        first = steps + 1
        for s in range(steps):
            tactile, angles = reading.tactile(), reading.hand.angles
            if planner is not None:
                k, _ = planner.plan(tactile, angles, (0.0, 0.0))
                action = actions[k]
            else:
                ev = chooser.evaluate(tactile, angles, reading.hand.torques)
                k = chooser.towards(ev, (0.0, 0.0))
                action = actions[k]
                if refine:
                    action = chooser.refine(tactile, angles, action, (0.0, 0.0), reading.hand.torques)
            pred = chooser.predict(tactile, angles, action[None], reading.hand.torques)
            predicted[r, s] = float(np.hypot(*pred.mean[0, 1:3].numpy()))
            reading = scene.apply(action)
            if not held(reading, chooser.grasp_strength):
                falls += reading.fallen
                lost += not reading.fallen
                actual[r, s + 1:] = np.nan
                break
            actual[r, s + 1] = _distance(reading)
            if actual[r, s + 1] <= 0.3 and first > steps:
                first = s + 1
        reached.append(first)
    return {"actual": np.nanmean(actual, axis=0).tolist(), "predicted": predicted.mean(axis=0).tolist(),
            "final": actual[:, -1].tolist(), "moves_to_0.3mm": reached, "falls": [falls], "lost": [lost]}


def run_skill(scene: RollScene, skill: RollStick, goal: RollGoal, period: float = 0.01,
              max_ticks: int = 400) -> tuple[DoneReason, Reading]:
    """The skill in the loop on the MuJoCo scene at ``period``: observation, target, tick."""

    def observe() -> Observation:
        q = scene.hand_positions()
        return Observation(float(scene.data.time), HandState(float(scene.data.time), "mujoco", q, np.zeros_like(q)))

    skill.reset(observe(), goal)
    for _ in range(max_ticks):
        if skill.done:
            break
        scene.tick(skill.step(observe()).positions, period)
    return skill.info.reason, scene.read()


