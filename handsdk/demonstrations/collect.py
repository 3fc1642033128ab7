"""Demonstrations in simulation, the seeds' way (seed 001 Sec. IV-A, seed 002 Sec. IV-A).

Posture interpolation control runs from random initial object positions placed by the XYZ
stage; every trial is recorded at the control rate (100 Hz) with its outcome, and only the
successful ones are kept (the seeds: 30 successful trials per task and object). Trials continue
until ``trials`` successes or ``max_attempts`` offsets.

Four demonstrators:

- ``servo`` (:class:`~handsdk.demonstrations.demonstrator.ContactServo`): interpolation corrected at
  every step so that the true contacts follow the centred trial's, while the grip holds; one try
  per offset. What it does at a step follows from the contacts at that step.
- ``adaptive`` (default): :class:`~handsdk.demonstrations.demonstrator.AdaptiveDemonstrator`, which
  uses the true final contacts to adapt its goal posture and tries again from the same offset,
  like a teleoperator who sees the object; each offset starts from the goal fitted (affine in
  the offset) to those that worked so far, then from those of the nearest offsets. Only the
  successful try is recorded.
- ``interpolation``: plain posture interpolation, the seeds' demonstrator.
- ``learned``: a trained controller (``learner``), one try per offset. Its successes are
  demonstrations of what it already does well: mixed into a fine-tune on a new object, they
  keep the older objects' behaviour when their own training data is not at hand (rehearsal by
  self-imitation; not in the seeds).
"""

from __future__ import annotations

import json
import logging
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from tqdm import tqdm

from handsdk.data.recorder import Recorder
from handsdk.demonstrations.demonstrator import AdaptiveDemonstrator, ContactServo, Demonstration
from handsdk.interfaces.errors import ConfigurationError
from handsdk.rig import Rig
from handsdk.sim.config import ObjectConfig
from handsdk.sim.tasks import Outcome, run_episode, trial_rig_config
from handsdk.skills.base import Skill, task_parameter
from handsdk.skills.interpolation import InterpolationSkill
from handsdk.skills.postures import Postures

if TYPE_CHECKING:
    from handsdk.models.policy import ControllerPolicy

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class CollectionReport:
    task: str
    object: str
    kept: int
    attempts: int
    folder: str
    demonstrator: str = "adaptive"
    tries: int = 0  # trials run in all, the adaptive demonstrator's retries included

    @property
    def success_rate(self) -> float:
        return self.kept / max(1, self.attempts)


def write_reports(path: Path, records: list[dict[str, Any]]) -> None:
    """Write a run's per-task reports to the folder's JSON list (``collection.json``,
    ``rollouts.json``), keeping the reports of other tasks and objects that earlier runs into the
    same folder wrote: a collection split across cores runs one task per process."""
    new = {(r.get("task"), r.get("object")) for r in records}
    try:
        earlier = [r for r in json.loads(path.read_text()) if (r.get("task"), r.get("object")) not in new]
    except (OSError, ValueError, AttributeError):  # none yet, or not a list of reports: start afresh
        earlier = []
    path.write_text(json.dumps(earlier + records, indent=1))


def random_offsets(rng: np.random.Generator, half_width: float,
                   centre: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """An initial object offset (3,) m, uniform in the stage's x-y square of ``half_width``
    about ``centre`` (m), z = 0."""
    return np.array([*(np.asarray(centre) + rng.uniform(-half_width, half_width, 2)), 0.0])


DEMONSTRATORS = ("adaptive", "servo", "interpolation", "learned")
WARM_STARTS = 3  # nearest earlier successes the adaptive demonstrator starts from, in turn


MIN_FIT = 8  # earlier successes before their goals are fitted as a function of the offset


def fitted_goal(found: list[tuple[np.ndarray, Demonstration]], offset: np.ndarray) -> np.ndarray | None:
    """The goal posture predicted at ``offset`` by a least-squares fit, affine in the x-y offset,
    of the goals that worked so far (None with fewer than ``MIN_FIT``). The corrections an offset
    needs grow about linearly with it, so the fit extrapolates to corners where plain
    interpolation drops the object and the nearest success is far away."""
    if len(found) < MIN_FIT:
        return None
    design = np.array([[o[0], o[1], 1.0] for o, _ in found])
    goals = np.array([demo.goal for _, demo in found])
    coef, *_ = np.linalg.lstsq(design, goals, rcond=None)
    return np.asarray(np.array([offset[0], offset[1], 1.0]) @ coef, dtype=float)


def adaptive_demonstration(rig: Rig, demonstrator: AdaptiveDemonstrator, task: float, offset: np.ndarray,
                           found: list[tuple[np.ndarray, Demonstration]]) -> tuple[Demonstration, int]:
    """Shoot from the goal fitted to the successes so far, then from the goals that worked at
    the nearest offsets (or from plain interpolation when there are none); returns the first
    success, or the last try, and the trials run."""
    nearest = sorted(found, key=lambda f: float(np.linalg.norm(f[0] - offset)))[:WARM_STARTS]
    fitted = fitted_goal(found, offset)
    starts: list[np.ndarray | None] = [] if fitted is None else [fitted]
    starts += [demo.goal for _, demo in nearest]
    starts = starts or [None]
    used = 0
    for start in starts:
        demo = demonstrator.demonstrate(rig, task, offset, warm_start=start)
        used += demo.tries
        if demo.outcome.success:
            break
    return demo, used


def check_learner(demonstrator: str, learner: object | None) -> None:
    """Raises ConfigurationError unless a learner comes exactly with the ``learned`` demonstrator."""
    if (demonstrator == "learned") != (learner is not None):
        raise ConfigurationError("--learner goes with the learned demonstrator, and it needs one")


def _one_try(demonstrator: str, rig: Rig, postures: Postures, task: float,
             learner: ControllerPolicy | None) -> Skill:
    """The skill a one-try demonstrator runs at each offset."""
    if demonstrator == "servo":
        return ContactServo.for_rig(rig, postures, task)
    if learner is not None:
        from handsdk.skills.learned import LearnedSkill

        return LearnedSkill(learner, postures, task=task, period=rig.period, name="learned")
    return InterpolationSkill(postures, period=rig.period)


def collect(out: Path, postures: Postures, task: str, obj: ObjectConfig, trials: int = 30,
            half_width: float = 0.005, seed: int = 0, max_attempts: int | None = None,
            keep_failures: bool = False, progress: bool | None = None,
            demonstrator: str = "adaptive", learner: ControllerPolicy | None = None,
            centre: tuple[float, float] = (0.0, 0.0), encoder_error: float = 0.0) -> CollectionReport:
    """Record demonstrations of ``task`` from random offsets (the square of ``half_width`` about
    ``centre``, m) until ``trials`` succeed.

    Episodes go to ``out`` (one HDF5 file each, :mod:`handsdk.data`), with task, task
    parameter, object, stage offset, controller and outcome as metadata. ``learner`` is the
    ``learned`` demonstrator's controller (and only its). ``encoder_error`` (rad): the world's
    joints miss their encoders (:func:`~handsdk.sim.tasks.episode.trial_rig_config`).
    """
    if demonstrator not in DEMONSTRATORS:
        raise ConfigurationError(f"unknown demonstrator {demonstrator!r}; known: {', '.join(DEMONSTRATORS)}")
    check_learner(demonstrator, learner)
    tau = task_parameter(task)
    rng = np.random.default_rng(seed)
    limit = max_attempts or trials * 4
    kept = attempts = tries = 0
    adaptive = AdaptiveDemonstrator(postures) if demonstrator == "adaptive" else None
    found: list[tuple[np.ndarray, Demonstration]] = []
    bar = tqdm(total=trials, desc=f"collect {task}", unit="trial", disable=progress is False,
               delay=0 if progress else 1)
    with Rig.from_config(trial_rig_config(seed, obj, encoder_error)) as rig, \
            Recorder(rig, out, progress=False) as recorder:
        one_try = _one_try(demonstrator, rig, postures, tau, learner)
        while kept < trials and attempts < limit:
            offset = random_offsets(rng, half_width, centre)
            attempts += 1
            demo = None
            if adaptive is not None:
                demo, used = adaptive_demonstration(rig, adaptive, tau, offset, found)
                tries += used
                if not demo.outcome.success and not keep_failures:
                    bar.set_postfix(attempts=attempts)
                    continue
            with recorder.episode(task=task, task_parameter=tau, object=obj, stage_offset=offset.tolist(),
                                  controller=demonstrator, postures=postures.name) as ep:
                outcome: Outcome
                if adaptive is not None and demo is not None:  # record the try that worked
                    outcome = adaptive.replay(rig, tau, offset, demo, on_step=ep.record)
                    if outcome.success:
                        found.append((offset, demo))
                else:
                    outcome = run_episode(rig, one_try, postures, tau, offset, on_step=ep.record)
                tries += 1
                ep.outcome = asdict(outcome)
            if outcome.success:
                kept += 1
                bar.update(1)
            elif not keep_failures and ep.path is not None:
                ep.path.unlink(missing_ok=True)
            bar.set_postfix(attempts=attempts)
    bar.close()
    if kept < trials:
        logger.warning("collected %d of %d successful %s trials in %d attempts", kept, trials, task, attempts)
    return CollectionReport(task, f"{obj.shape}_{round(obj.size * 1000)}", kept, attempts, str(out),
                            demonstrator, tries)
