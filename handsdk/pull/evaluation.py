"""Seed 004's protocols: held-out splits, the forward model's rollout error, how early the
evaluator detects drops, and planned pulls and rolls against interpolation control on the sim."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from handsdk.pull.demonstrations import Trial
from handsdk.pull.features import simple_features
from handsdk.pull.forward_model import ForwardModel, subsample
from handsdk.pull.stability import ThresholdEvaluator, detection_lead
from handsdk.pull.tasks import succeeded, task_postures
from handsdk.rig import Rig
from handsdk.sim.tasks.twendy_regrasp import RegraspPostures, run_regrasp_trial
from handsdk.skills.base import Skill

Array = npt.NDArray[np.float64]


def split_trials(trials: Sequence[Trial], n_success: int, n_failure: int, seed: int = 0
                 ) -> tuple[list[Trial], list[Trial]]:
    """(train, test): ``n_success`` successful and ``n_failure`` failed trials drawn for the test
    (Sec. III-A: 10 and 10 of 300), the rest for training."""
    rng = np.random.default_rng(seed)
    ok = [i for i, t in enumerate(trials) if t.info.success]
    bad = [i for i, t in enumerate(trials) if not t.info.success]
    test = set(rng.choice(ok, min(n_success, len(ok)), replace=False).tolist()) | \
        set(rng.choice(bad, min(n_failure, len(bad)), replace=False).tolist())
    return [t for i, t in enumerate(trials) if i not in test], [t for i, t in enumerate(trials) if i in test]


@dataclass(frozen=True)
class SeriesView:
    """A trial at its used time steps (Sec. III-A): motors, measured and predicted touch, and
    the drop's index among them (-1: no drop)."""

    motors: Array
    measured: Array
    predicted: Array
    drop: int


def series_view(model: ForwardModel, trial: Trial) -> SeriesView:
    keep = subsample(trial.motors, model.scaling)
    predicted = model.rollout(trial.motors[keep], trial.touch[keep[0]])
    drop = -1
    if trial.info.drop_step >= 0:
        after = np.flatnonzero(keep >= trial.info.drop_step)
        drop = int(after[0]) if after.size else len(keep) - 1
    return SeriesView(trial.motors[keep], trial.touch[keep], predicted, drop)


def rollout_errors(model: ForwardModel, views: Sequence[SeriesView]) -> tuple[float, float]:
    """Mean and std of |predicted - measured| (scaled to [-1, 1], all 14 values, every used step
    of a success, those up to the drop of a failure), as Sec. III-A reports them."""
    s = model.scaling
    errors = [np.abs(s.touch(v.predicted) - s.touch(v.measured))[: (v.drop + 1 if v.drop >= 0 else None)]
              for v in views]
    pooled = np.concatenate(errors)
    return float(pooled.mean()), float(pooled.std())


def fitting_series(views: Sequence[SeriesView], predicted: bool) -> list[tuple[Array, int]]:
    """(simple features (T, 3), drop index) per view, from the predicted or measured touch."""
    return [(simple_features(v.motors, v.predicted if predicted else v.measured), v.drop) for v in views]


@dataclass(frozen=True)
class Detection:
    leads: list[int | None]  # per dropped trial: steps flagged before the drop (None: missed)
    false_alarms: int  # successes flagged anywhere
    successes: int

    @property
    def within(self) -> int:
        """Drops flagged at the drop or at most four steps early (Sec. IV-A)."""
        return sum(lead is not None and 0 <= lead <= 4 for lead in self.leads)


def drop_detection(evaluator: ThresholdEvaluator, series: Sequence[tuple[Array, int]]) -> Detection:
    leads: list[int | None] = []
    alarms = successes = 0
    for features, drop in series:
        flags = evaluator.unstable_features(features)
        if drop < 0:
            successes += 1
            alarms += bool(flags.any())
        else:
            leads.append(detection_lead(flags, drop))
    return Detection(leads, alarms, successes)


def success_rate(outcomes: Sequence[bool]) -> float:
    return float(np.mean(outcomes)) if outcomes else float("nan")


def run_skill_trial(rig: Rig, task: str, size: float, offset: tuple[float, float, float],
                    skill: Callable[[RegraspPostures], Skill]) -> bool:
    """One trial of ``task`` on a TWENDY-ONE MuJoCo rig holding a sphere of ``size`` m placed at
    ``offset`` (stage frame, m): grasp, release, run the skill, judge the final grasp."""
    world = rig.hand.world  # type: ignore[attr-defined]
    postures = task_postures(task, size)
    start: list[Array] = []

    def factory(p: RegraspPostures) -> Skill:
        start.append(world.object_position())
        return skill(p)

    run_regrasp_trial(rig, postures, offset, factory)
    return succeeded(task, world, start[0])


@dataclass(frozen=True)
class SkillComparison:
    """Successes of the planned skill and of interpolation control, per start offset (m)."""

    offsets: list[tuple[float, float, float]]
    planned: list[bool]
    interpolation: list[bool]

    def where_interpolation_fails(self) -> float:
        """The planned skill's success rate over the offsets where interpolation failed."""
        return success_rate([p for p, i in zip(self.planned, self.interpolation, strict=True) if not i])


def compare_skills(task: str, size: float, offsets: Sequence[tuple[float, float, float]],
                   planned: Callable[[RegraspPostures], Skill], seed: int = 0) -> SkillComparison:
    """Each offset once with the planned skill and once with interpolation control (seed 004's
    baseline: "simple interpolation control ... is not robust"), judged by the final grasp."""
    from handsdk.pull.demonstrations import OBJECT_MASS
    from handsdk.sim.config import ObjectConfig
    from handsdk.sim.tasks.twendy_regrasp import interpolation, regrasp_rig

    done_p, done_i = [], []
    with regrasp_rig(ObjectConfig(shape="sphere", size=size, mass=OBJECT_MASS), seed=seed) as rig:
        for offset in offsets:
            done_i.append(run_skill_trial(rig, task, size, offset, interpolation))
            done_p.append(run_skill_trial(rig, task, size, offset, planned))
    return SkillComparison(list(offsets), done_p, done_i)
