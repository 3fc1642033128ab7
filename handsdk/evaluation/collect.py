"""Demonstrations in simulation, the seeds' way (seed 001 Sec. IV-A, seed 002 Sec. IV-A).

Posture interpolation control runs from random initial object positions placed by the XYZ
stage; every trial is recorded at the control rate (100 Hz) with its outcome, and only the
successful ones are kept (the seeds: 30 successful trials per task and object). Trials continue
until ``trials`` successes or ``max_attempts``.

The issue also asks for a demonstrator that, like a teleoperator, uses the true object position
to adapt its start and goal postures, so that demonstrations cover positions from which plain
interpolation fails. That is not here yet: docs/architecture.md ("Open: learned skills that beat
interpolation") lists what was tried and measured.
"""

from __future__ import annotations

import logging
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from handsdk.config import seed_rig_config
from handsdk.data.recorder import Recorder
from handsdk.evaluation.episode import run_episode
from handsdk.evaluation.outcome import Outcome
from handsdk.rig import Rig
from handsdk.sim.config import ObjectConfig
from handsdk.skills.base import task_parameter
from handsdk.skills.interpolation import InterpolationSkill
from handsdk.skills.postures import Postures

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class CollectionReport:
    task: str
    object: str
    kept: int
    attempts: int
    folder: str

    @property
    def success_rate(self) -> float:
        return self.kept / max(1, self.attempts)


def random_offsets(rng: np.random.Generator, half_width: float) -> np.ndarray:
    """An initial object offset (3,) m, uniform in the stage's x-y square, z = 0."""
    return np.array([*rng.uniform(-half_width, half_width, 2), 0.0])


def collect(out: Path, postures: Postures, task: str, obj: ObjectConfig, trials: int = 30,
            half_width: float = 0.005, seed: int = 0, max_attempts: int | None = None,
            keep_failures: bool = False, progress: bool | None = None) -> CollectionReport:
    """Record interpolation trials of ``task`` from random offsets until ``trials`` succeed.

    Episodes go to ``out`` (one HDF5 file each, :mod:`handsdk.data`), with task, task
    parameter, object, stage offset, controller and outcome as metadata.
    """
    tau = task_parameter(task)
    rng = np.random.default_rng(seed)
    limit = max_attempts or trials * 4
    kept = attempts = 0
    bar = tqdm(total=trials, desc=f"collect {task}", unit="trial", disable=progress is False,
               delay=0 if progress else 1)
    with Rig.from_config(seed_rig_config(seed=seed, object=obj.model_dump())) as rig, \
            Recorder(rig, out, progress=False) as recorder:
        while kept < trials and attempts < limit:
            offset = random_offsets(rng, half_width)
            attempts += 1
            with recorder.episode(task=task, task_parameter=tau, object=obj, stage_offset=offset.tolist(),
                                  controller="interpolation", postures=postures.name) as ep:
                outcome: Outcome = run_episode(rig, InterpolationSkill(postures, period=rig.period),
                                               postures, tau, offset, on_step=ep.record)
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
    return CollectionReport(task, f"{obj.shape}_{round(obj.size * 1000)}", kept, attempts, str(out))
