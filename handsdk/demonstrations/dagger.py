"""Learner rollouts labelled by an expert (DAgger, Ross et al. 2011), against covariate shift.

A network cloned from demonstrations sees, in closed loop, states no demonstration visited: its
own corrections have moved the joints, and the joints are what tells it most about where the
object is. Measured on the shipped CNN-LSTM push (validation offsets, seed 7): fed the
demonstrations' own observations, its final goal correction is within 0.05 rad of the
demonstrator's, but in closed loop it shrinks to a third at -x offsets, and it fails there.
Each correction it leaves out makes the joints read as a smaller offset, which asks for a
smaller correction.

:func:`collect_rollouts` runs the learner (optionally blended with the expert, ``mix``) from
random offsets and records every grasped trial, successful or not, with the expert's goal
correction for the *true* offset as its label (``outcome.extra["expert_goal_correction"]``).
The expert is the correction map at the true offset, the ceiling of
:mod:`handsdk.demonstrations.ceiling`: the demonstrator's open-loop command, so the label at each
step is ``nominal + expert_goal_correction * progress`` whatever the learner did before.
:func:`relabel_rollouts` gives recorded rollouts another expert's label (a map from better
demonstrations), so the states they visited are kept when the expert changes.
Training on the demonstrations plus these rollouts (``--joint-target correction`` or
``goal_correction``; :class:`handsdk.data.features.StepArrays` reads the label) teaches the
network what to command from the states its own errors lead to.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from tqdm import tqdm

from handsdk.data.episode import read_metadata, update_metadata
from handsdk.data.features import EXPERT_LABEL
from handsdk.data.recorder import Recorder
from handsdk.demonstrations.collect import random_offsets
from handsdk.interfaces import JointTarget, Observation
from handsdk.interfaces.errors import ConfigurationError
from handsdk.models.policy import ControllerPolicy
from handsdk.rig import Rig
from handsdk.sim.config import ObjectConfig
from handsdk.sim.tasks import ENCODER_OFFSETS, run_episode, trial_rig_config
from handsdk.skills.base import Skill, SkillInfo, task_parameter
from handsdk.skills.correction_map import ACTIVE, CorrectionMap, place_of
from handsdk.skills.learned import LearnedSkill
from handsdk.skills.postures import Postures

CONTROLLER = "dagger"  # the episodes' controller attribute


class BlendedSkill(Skill):
    """The learner's target blended with the expert's on the index and thumb joints:
    ``(1 - mix) * learner + mix * (nominal + goal_correction * progress)``. Its steps, progress
    and end are the learner's."""

    name = "dagger"

    def __init__(self, learner: LearnedSkill, goal_correction: np.ndarray, mix: float) -> None:
        super().__init__()
        if not 0.0 <= mix <= 1.0:
            raise ConfigurationError(f"mix must lie in [0, 1], not {mix}")
        self.learner = learner
        self.goal_correction = np.asarray(goal_correction, dtype=float)
        self.mix = mix

    def reset(self, obs: Observation, task: str | float | None = None) -> None:
        self.learner.reset(obs, task)

    def start_from(self, start: np.ndarray) -> None:
        self.learner.start_from(start)

    def step(self, obs: Observation) -> JointTarget:
        target = self.learner.step(obs)
        if self.mix == 0.0:
            return target
        postures = self.learner.postures
        elapsed = min(self.learner.info.steps * self.learner.period, self.learner.duration)
        progress = min(1.0, elapsed / postures.duration)
        expert = postures.interpolated(self.learner.info.task, elapsed)[ACTIVE] + self.goal_correction * progress
        blended = np.array(target.positions, dtype=float)
        blended[ACTIVE] = (1 - self.mix) * blended[ACTIVE] + self.mix * expert
        return JointTarget(blended, timestamp=target.timestamp)

    @property
    def info(self) -> SkillInfo:
        return self.learner.info

    @property
    def done(self) -> bool:
        return self.learner.done


@dataclass(frozen=True)
class RolloutReport:
    task: str
    object: str
    kept: int  # grasped rollouts recorded
    successes: int  # of them, how many the learner (or blend) completed
    folder: str
    mix: float


def collect_rollouts(out: Path, postures: Postures, task: str, obj: ObjectConfig, learner: ControllerPolicy,
                     expert: CorrectionMap, trials: int = 100, half_width: float = 0.005, seed: int = 0,
                     mix: float = 0.0, progress: bool | None = None,
                     centre: tuple[float, float] = (0.0, 0.0), encoder_error: float = 0.0) -> RolloutReport:
    """Record ``trials`` grasped rollouts of ``learner`` (blended with ``expert`` by ``mix``) from
    random offsets (the square of ``half_width`` about ``centre``, m), each labelled with the
    expert's goal correction at its true offset. A ``centre`` off zero aims the rollouts at the
    corner where the learner fails (``handsdk eval``'s outcomes say where). ``encoder_error``
    (rad): as :func:`~handsdk.demonstrations.collect.collect`'s; each label then allows for the
    trial's draw (:func:`expert_label`), which the blend (``mix``) does not know beforehand."""
    tau = task_parameter(task)
    rng = np.random.default_rng(seed)
    kept = successes = attempts = 0
    bar = tqdm(total=trials, desc=f"rollouts {task}", unit="trial", disable=progress is False,
               delay=0 if progress else 1)
    with Rig.from_config(trial_rig_config(seed, obj, encoder_error)) as rig, \
            Recorder(rig, out, progress=False) as recorder:
        while kept < trials and attempts < 4 * trials:
            attempts += 1
            offset = random_offsets(rng, half_width, centre)
            label = expert(np.array([offset[0], offset[1], obj.size]))
            skill = BlendedSkill(LearnedSkill(learner, postures, task=tau, period=rig.period), label, mix)
            with recorder.episode(task=task, task_parameter=tau, object=obj, stage_offset=offset.tolist(),
                                  controller=CONTROLLER, postures=postures.name, mix=mix) as ep:
                outcome = run_episode(rig, skill, postures, tau, offset, on_step=ep.record)
                label = expert_label(expert, np.array([offset[0], offset[1], obj.size]), outcome.extra)
                outcome = dataclasses.replace(outcome, extra={**outcome.extra, EXPERT_LABEL: label.tolist()})
                ep.outcome = asdict(outcome)
            if not outcome.grasped:  # the skill never ran: nothing to learn from
                if ep.path is not None:
                    ep.path.unlink(missing_ok=True)
                continue
            kept += 1
            successes += outcome.success
            bar.update(1)
            bar.set_postfix(success=f"{successes}/{kept}")
    bar.close()
    return RolloutReport(task, f"{obj.shape}_{round(obj.size * 1000)}", kept, successes, str(out), mix)


def expert_label(expert: CorrectionMap, place: npt.ArrayLike, extra: Mapping[str, Any]) -> npt.NDArray[np.float64]:
    """(8,) rad: ``expert``'s goal correction at ``place`` ((3,) m: stage x, y, object size),
    less the trial's encoder offsets (``extra["encoder_offsets"]``, recorded when the world had
    an ``encoder_error``): the map knows where the links must end, and the hand's hidden error
    moves them off what it commands, so a teleoperator who sees the hand commands that much
    less. The expert's knowledge, not the learner's: the learner sees only the readings."""
    label = expert(place)
    offsets = extra.get(ENCODER_OFFSETS)
    return label if offsets is None else np.asarray(label - np.asarray(offsets, dtype=float)[ACTIVE], dtype=float)


@dataclass(frozen=True)
class RelabelReport:
    relabelled: int
    skipped: int  # not expert-labelled rollouts, or of a task or object the expert has no map for


def relabel_rollouts(paths: Iterable[Path], expert: Mapping[float, CorrectionMap], name: str = "") -> RelabelReport:
    """Label recorded rollouts (``paths``: episode files) with ``expert``'s goal correction at
    each one's true offset, in place, where the expert's map of their task was made on their
    object (a map tells objects apart by size only: a sphere's map would mislabel an egg). The
    label it replaces is kept in the outcome's extra as ``previous_<label>``, the expert's
    ``name`` as ``relabelled_by``."""
    relabelled = skipped = 0
    for path in paths:
        attrs = read_metadata(path)
        outcome = attrs.get("outcome")
        tau = float(attrs.get("task_parameter", np.nan))
        if (attrs.get("controller") != CONTROLLER or not isinstance(outcome, dict) or tau not in expert
                or not expert[tau].made_on(attrs.get("object"))):
            skipped += 1
            continue
        extra = dict(outcome.get("extra") or {})
        previous = extra.get(f"previous_{EXPERT_LABEL}", extra.get(EXPERT_LABEL))
        extra.update({EXPERT_LABEL: expert_label(expert[tau], place_of(attrs), extra).tolist(),
                      f"previous_{EXPERT_LABEL}": previous,
                      "relabelled_by": name})
        update_metadata(path, outcome={**outcome, "extra": extra})
        relabelled += 1
    return RelabelReport(relabelled, skipped)
