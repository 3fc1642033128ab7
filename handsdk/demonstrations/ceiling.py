"""The ceiling of cloning the adaptive demonstrator: what its corrections do at the true offset.

A learned controller sees the sensors, not the offset, so the best that imitating the adaptive
demonstrator can do is to infer the offset and apply the corrections the demonstrations used
there. :func:`ceiling_outcomes` measures that bound directly: the
:class:`~handsdk.skills.correction_map.CorrectionMapSkill` told the *true* offset, optionally
with Gaussian error on it (to model an estimate), or located by an
:class:`~handsdk.skills.correction_map.OffsetEstimator` from the sensors.

Where this yardstick stays below a goal, no clone of these demonstrations reaches the goal: the
task is too sensitive to the offset for one correction per offset to work from nearby ones too.
``handsdk ceiling`` runs it on the offsets ``handsdk eval`` draws for the same seed.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import numpy.typing as npt

from handsdk.rig import Rig
from handsdk.sim.config import ObjectConfig
from handsdk.sim.tasks import Outcome, run_episode, trial_rig_config
from handsdk.skills.base import task_parameter
from handsdk.skills.correction_map import CorrectionMap, CorrectionMapSkill, OffsetEstimator
from handsdk.skills.postures import Postures


def ceiling_outcomes(correction_map: CorrectionMap, postures: Postures, task: str | float,
                     offsets: npt.ArrayLike, obj: ObjectConfig | None = None, offset_error: float = 0.0,
                     seed: int = 0, estimator: OffsetEstimator | None = None,
                     encoder_error: float = 0.0) -> list[Outcome]:
    """One :class:`CorrectionMapSkill` trial per offset ((N, 3) m), locating the object by the
    true offset plus Gaussian error of ``offset_error`` m (s.d., per axis, drawn from ``seed``),
    or with ``estimator`` from the sensors.

    The outcomes keep the true offset; ``extra`` holds the offset error used (None: estimated)
    and where the object was located ((3,) m: stage x, y, object size).
    """
    tau = task_parameter(task)
    rng = np.random.default_rng(seed)
    obj = obj or ObjectConfig()
    size = obj.size
    config = trial_rig_config(seed, obj, encoder_error)
    outcomes = []
    with Rig.from_config(config) as rig:
        for offset in np.atleast_2d(np.asarray(offsets, dtype=float)):
            error = rng.normal(0.0, offset_error, 2) if offset_error > 0 else np.zeros(2)
            truth = np.array([*(offset[:2] + error), size])
            locate = estimator or (lambda obs, truth=truth: truth)
            skill = CorrectionMapSkill(postures, {tau: correction_map}, locate, period=rig.period)
            outcome = run_episode(rig, skill, postures, tau, offset)
            located = None if skill.located is None else skill.located.tolist()
            outcomes.append(dataclasses.replace(
                outcome, controller="demonstrations at the " + ("estimated" if estimator else "true") + " offset",
                extra={**outcome.extra, "offset_error": None if estimator else offset_error, "located": located}))
    return outcomes
