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
It reads the true offset, so it is a measurement in simulation, not a controller for hardware.
``handsdk ceiling`` runs it on the offsets ``handsdk eval`` draws for the same seed.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

import numpy as np
import numpy.typing as npt

from handsdk.config import seed_rig_config
from handsdk.data.episode import open_episodes
from handsdk.evaluation.demonstrator import GOAL_JOINTS
from handsdk.evaluation.episode import run_episode
from handsdk.evaluation.outcome import Outcome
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


def ceiling_outcomes(correction_map: CorrectionMap, postures: Postures, task: str | float,
                     offsets: npt.ArrayLike, obj: ObjectConfig | None = None, offset_error: float = 0.0,
                     seed: int = 0) -> list[Outcome]:
    """One trial per offset ((N, 3) m): interpolation towards the goal corrected at the offset
    plus Gaussian error of ``offset_error`` m (s.d., per axis, drawn from ``seed``).

    The outcomes keep the true offset; ``extra`` holds the offset error used.
    """
    tau = task_parameter(task)
    rng = np.random.default_rng(seed)
    config = seed_rig_config(seed=seed, **({} if obj is None else {"object": obj.model_dump()}))
    outcomes = []
    with Rig.from_config(config) as rig:  # interpolation is open loop: the sensor noise is moot
        for offset in np.atleast_2d(np.asarray(offsets, dtype=float)):
            estimate = offset[:2] + rng.normal(0.0, offset_error, 2) if offset_error > 0 else offset[:2]
            goal = postures.goal(tau).copy()
            goal[GOAL_JOINTS] += correction_map(estimate)
            skill = InterpolationSkill(dataclasses.replace(postures, goals={tau: goal}), period=rig.period)
            outcome = run_episode(rig, skill, postures, tau, offset)
            outcomes.append(dataclasses.replace(outcome, controller="demonstrations at the offset",
                                                extra={"offset_error": offset_error}))
    return outcomes
