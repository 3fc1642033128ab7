"""Seed 000's evaluation protocol in simulation: held-out placements and objects, each trial judged
as the seed judges the final grasp (the object still held by index and thumb, the fingertips turned
from a vertical to a horizontal line: :func:`~handsdk.sim.tasks.twendy_regrasp.run_regrasp_trial`),
with the largest fingertip force of the motion (Sec. V-B, Fig. 7) and the size read from the grasp.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from handsdk.interfaces.errors import ConfigurationError
from handsdk.regrasp.demonstrations import OBJECT_MASS, object_label, random_offset
from handsdk.rig import Rig
from handsdk.sim.config import ObjectConfig
from handsdk.sim.tasks.twendy_regrasp import (
    RegraspPostures,
    interpolation,
    regrasp_postures,
    regrasp_rig,
    run_regrasp_trial,
)
from handsdk.skills.base import Skill

# Seed 000 Sec. V-C: the untrained sizes, and its untrained shapes (egg, cube) at 30-50 mm.
UNTRAINED_OBJECTS: tuple[tuple[str, float], ...] = (
    ("sphere", 0.03), ("sphere", 0.05), ("cylinder", 0.03), ("cylinder", 0.05),
    ("egg", 0.03), ("egg", 0.05), ("cube", 0.03), ("cube", 0.05))


@dataclass(frozen=True)
class Trial:
    shape: str
    size: float  # m
    offset: tuple[float, float, float]  # m, stage frame, off the start pinch's centre


@dataclass(frozen=True)
class TrialResult:
    trial: Trial
    success: bool
    held: bool
    turn_end_deg: float
    max_force_n: float  # largest F/T force magnitude of either fingertip during the motion
    estimated_size: float  # m, the skill's reading of the grasp (NaN where it reads none)
    duration_s: float


def placements(objects: Sequence[tuple[str, float]], per_object: int, seed: int,
               reach_mm: float = 5.0) -> list[Trial]:
    """``per_object`` random placements of each object (a seed of its own: held out from the
    demonstrations' placements)."""
    if per_object < 1:
        raise ConfigurationError(f"at least one trial per object, got {per_object}")
    rng = np.random.default_rng(10_000 + seed)
    return [Trial(s, d, random_offset(rng, reach_mm)) for s, d in objects for _ in range(per_object)]


SkillFactory = Callable[[Trial, RegraspPostures], Skill]


def run_trials(trials: Sequence[Trial], skill: SkillFactory, seed: int = 0) -> list[TrialResult]:
    """Every trial on a fresh TWENDY-ONE MuJoCo rig."""
    return [run_trial(trial, skill, seed * 1000 + k) for k, trial in enumerate(trials)]


def run_trial(trial: Trial, skill: SkillFactory, seed: int = 0) -> TrialResult:
    """One trial: place, grasp, release, the skill's motion, judged; the fingertip forces watched."""
    postures = regrasp_postures(trial.shape, trial.size)
    obj = ObjectConfig(shape=trial.shape, size=trial.size, mass=OBJECT_MASS)
    force = [0.0]
    made: list[Skill] = []

    def watch(r: Rig, step: int) -> None:
        force[0] = max([force[0], *(float(np.linalg.norm(w.force)) for w in r.observe().wrenches.values())])

    def make(p: RegraspPostures) -> Skill:
        made.append(skill(trial, p))
        return made[-1]

    with regrasp_rig(obj, seed=seed) as rig:
        outcome = run_regrasp_trial(rig, postures, trial.offset, make, on_step=watch)
    size = float(getattr(made[-1], "size_m", float("nan")))
    return TrialResult(trial, outcome.success, outcome.held, outcome.turn_end_deg, force[0], size,
                       made[-1].info.steps * rig.period)


def interpolation_skill(trial: Trial, postures: RegraspPostures) -> Skill:
    """The interpolation baseline (seed 000 Sec. I; postures solved for the true object)."""
    return interpolation(postures)


def summary(results: Sequence[TrialResult]) -> dict[str, tuple[int, int]]:
    """object label -> (successes, trials), plus ``"all"``."""
    out: dict[str, tuple[int, int]] = {}
    for r in results:
        key = object_label(r.trial.shape, r.trial.size)
        s, n = out.get(key, (0, 0))
        out[key] = (s + r.success, n + 1)
    out["all"] = (sum(r.success for r in results), len(results))
    return out
