"""The ceiling of cloning the adaptive demonstrator: what its corrections do at the true offset.

The adaptive demonstrator (:mod:`handsdk.evaluation.demonstrator`) finds one goal correction per
initial offset. A learned controller sees the sensors, not the offset, so the best that imitation
can do is to infer the offset and apply the corrections the demonstrations used there. This
module measures that bound directly: posture interpolation whose goal is corrected by the
demonstrations' corrections at the *true* offset (inverse-distance weighting of the nearest
demonstrations, :class:`CorrectionMap`), optionally with Gaussian error on the offset, to model
an estimate from the taxels and F/T.

Where this yardstick stays below a goal, no clone of these demonstrations reaches the goal: the
task is too sensitive to the offset for one correction per offset to work from nearby ones too.
With the true offset it is a measurement in simulation, not a controller for hardware.

:class:`OffsetEstimator` replaces the true offset with an estimate from what the skill sees
when it starts (taxels, F/T and joints of the settled grasp; ridge regression fitted on the
demonstrations' first steps). Then :class:`CorrectionMapSkill` is a clone that needs no ground
truth: it locates the object once and runs the demonstrations' motion for that offset.
``handsdk ceiling`` runs them on the offsets ``handsdk eval`` draws for the same seed.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable

import numpy as np
import numpy.typing as npt

from handsdk.config import seed_rig_config
from handsdk.data.episode import Episode, open_episodes
from handsdk.evaluation.demonstrator import GOAL_JOINTS
from handsdk.evaluation.episode import run_episode
from handsdk.evaluation.outcome import Outcome
from handsdk.interfaces import Observation
from handsdk.interfaces.errors import ConfigurationError
from handsdk.rig import Rig
from handsdk.sim.config import ObjectConfig
from handsdk.skills.base import task_parameter
from handsdk.skills.interpolation import InterpolationSkill
from handsdk.skills.postures import Postures

SOFTENING = 1e-4  # m added to each distance, so a demonstration at the very offset does not
# take all the weight by division by zero


@dataclass(frozen=True)
class CorrectionMap:
    """The demonstrations' goal corrections as a function of the stage offset.

    Attributes:
        offsets: (N, 2) m, stage x-y of each demonstration.
        corrections: (N, 8) rad, its correction of the index/thumb goal joints.
        neighbours: how many of the nearest demonstrations are blended.
    """

    offsets: npt.NDArray[np.float64]
    corrections: npt.NDArray[np.float64]
    neighbours: int = 4

    def __post_init__(self) -> None:
        if len(self.offsets) == 0 or self.offsets.shape != (len(self.corrections), 2):
            raise ValueError("a correction map needs (N, 2) offsets and (N, 8) corrections, N >= 1")
        if self.neighbours < 1:
            raise ValueError("neighbours must be at least 1")

    @classmethod
    def from_episodes(cls, roots: Iterable[str | Path], task: str, neighbours: int = 4) -> "CorrectionMap":
        """The successful adaptive demonstrations of ``task`` under ``roots`` (``handsdk collect``
        folders).

        Raises:
            ConfigurationError: none there.
        """
        offsets, corrections = [], []
        for root in roots:
            for ep in open_episodes(root):
                correction = ep.outcome.get("extra", {}).get("goal_correction")
                if ep.task != task or not ep.outcome.get("success") or correction is None:
                    continue
                offsets.append(np.asarray(ep.attrs["stage_offset"], dtype=float)[:2])
                corrections.append(np.asarray(correction, dtype=float))
        if not offsets:
            raise ConfigurationError(f"no successful adaptive demonstrations of {task!r} under "
                                     f"{', '.join(map(str, roots))} (record them with handsdk collect)")
        return cls(np.array(offsets), np.array(corrections), neighbours)

    def __call__(self, offset: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """(8,) rad: the blended correction at a stage offset ((2,) or (3,) m)."""
        xy = np.asarray(offset, dtype=float)[:2]
        distance = np.linalg.norm(self.offsets - xy, axis=1)
        nearest = np.argsort(distance)[: self.neighbours]
        weights = 1.0 / (distance[nearest] + SOFTENING)
        return np.asarray(weights @ self.corrections[nearest] / weights.sum(), dtype=float)


def start_features(index_forces: npt.ArrayLike, thumb_forces: npt.ArrayLike, index_wrench: npt.ArrayLike,
                   thumb_wrench: npt.ArrayLike, joints: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """The estimator's inputs: both pads' taxel forces (24, 3), both F/T wrenches (force N,
    torque N*m scaled by 100 to the forces' size) and the 8 index/thumb joints."""
    scale = np.array([1.0, 1, 1, 100, 100, 100])
    return np.concatenate([np.ravel(index_forces), np.ravel(thumb_forces),
                           np.asarray(index_wrench, dtype=float) * scale,
                           np.asarray(thumb_wrench, dtype=float) * scale,
                           np.asarray(joints, dtype=float)[GOAL_JOINTS]])


def observation_features(obs: Observation) -> npt.NDArray[np.float64]:
    w = {f: np.concatenate([obs.wrenches[f].force, obs.wrenches[f].torque]) for f in ("index", "thumb")}
    return start_features(obs.tactile["index"].forces, obs.tactile["thumb"].forces, w["index"], w["thumb"],
                          obs.hand.positions)


def episode_start_features(ep: Episode) -> npt.NDArray[np.float64]:
    """:func:`start_features` of an episode's first step (the observation its skill started on)."""
    w = {f: np.concatenate([ep.at_steps(f"force_torque/{f}", "force")[0],
                            ep.at_steps(f"force_torque/{f}", "torque")[0]]) for f in ("index", "thumb")}
    return start_features(ep.at_steps("tactile/index", "forces")[0], ep.at_steps("tactile/thumb", "forces")[0],
                          w["index"], w["thumb"], ep.at_steps("hand", "positions")[0])


@dataclass(frozen=True)
class OffsetEstimator:
    """The stage offset (x, y, m) from the start grasp's sensors: ridge regression on
    standardised :func:`start_features`."""

    mean: npt.NDArray[np.float64]
    scale: npt.NDArray[np.float64]
    weights: npt.NDArray[np.float64]  # (n_features, 2)
    intercept: npt.NDArray[np.float64]  # (2,) m, the mean offset (not shrunk by the ridge)

    @classmethod
    def fit(cls, roots: Iterable[str | Path], ridge: float = 0.3) -> "OffsetEstimator":
        """On the first steps of the episodes under ``roots`` (any task).

        Raises:
            ConfigurationError: no episodes there.
        """
        features, offsets = [], []
        for root in roots:
            for ep in open_episodes(root):
                features.append(episode_start_features(ep))
                offsets.append(np.asarray(ep.attrs["stage_offset"], dtype=float)[:2])
        if not features:
            raise ConfigurationError(f"no episodes under {', '.join(map(str, roots))} to fit an estimator on")
        x, y = np.array(features), np.array(offsets)
        mean, scale = x.mean(axis=0), x.std(axis=0) + 1e-9
        z, intercept = (x - mean) / scale, y.mean(axis=0)
        weights = np.linalg.solve(z.T @ z + ridge * np.eye(z.shape[1]), z.T @ (y - intercept))
        return cls(mean, scale, weights, intercept)

    def __call__(self, obs: Observation) -> npt.NDArray[np.float64]:
        return self.predict(observation_features(obs))

    def predict(self, features: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """(2,) m from :func:`start_features` (or (N, 2) from (N, n_features))."""
        z = (np.asarray(features, dtype=float) - self.mean) / self.scale
        return np.asarray(z @ self.weights + self.intercept, dtype=float)


class CorrectionMapSkill(InterpolationSkill):
    """Posture interpolation towards the goal the demonstrations used at the object's offset,
    located once when the skill starts (``locate``: an :class:`OffsetEstimator`, or the true
    offset in a measurement)."""

    name = "correction map"

    def __init__(self, postures: Postures, correction_map: CorrectionMap,
                 locate: Callable[[Observation], npt.ArrayLike], period: float = 0.01) -> None:
        super().__init__(postures, period)
        self.nominal = postures
        self.correction_map = correction_map
        self.locate = locate
        self.located: npt.NDArray[np.float64] | None = None

    def reset(self, obs: Observation, task: str | float | None = None) -> None:
        self.nominal.check_task(task)
        tau = task_parameter(task)
        self.located = np.asarray(self.locate(obs), dtype=float)[:2]
        goal = self.nominal.goal(tau).copy()
        goal[GOAL_JOINTS] += self.correction_map(self.located)
        self.postures = dataclasses.replace(self.nominal, goals={tau: goal})
        super().reset(obs, task)


def ceiling_outcomes(correction_map: CorrectionMap, postures: Postures, task: str | float,
                     offsets: npt.ArrayLike, obj: ObjectConfig | None = None, offset_error: float = 0.0,
                     seed: int = 0, estimator: OffsetEstimator | None = None) -> list[Outcome]:
    """One :class:`CorrectionMapSkill` trial per offset ((N, 3) m), locating the object by the
    true offset plus Gaussian error of ``offset_error`` m (s.d., per axis, drawn from ``seed``),
    or with ``estimator`` from the sensors.

    The outcomes keep the true offset; ``extra`` holds the offset error used (None: estimated)
    and where the object was located.
    """
    tau = task_parameter(task)
    rng = np.random.default_rng(seed)
    config = seed_rig_config(seed=seed, **({} if obj is None else {"object": obj.model_dump()}))
    outcomes = []
    with Rig.from_config(config) as rig:
        for offset in np.atleast_2d(np.asarray(offsets, dtype=float)):
            error = rng.normal(0.0, offset_error, 2) if offset_error > 0 else np.zeros(2)
            locate = estimator or (lambda obs, truth=offset[:2] + error: truth)
            skill = CorrectionMapSkill(postures, correction_map, locate, period=rig.period)
            outcome = run_episode(rig, skill, postures, tau, offset)
            located = None if skill.located is None else skill.located.tolist()
            outcomes.append(dataclasses.replace(
                outcome, controller="demonstrations at the " + ("estimated" if estimator else "true") + " offset",
                extra={"offset_error": None if estimator else offset_error, "located": located}))
    return outcomes
