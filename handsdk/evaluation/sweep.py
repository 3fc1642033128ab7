"""An evaluation's trials as a sweep (:mod:`handsdk.sweeps`): what one trial needs to run anywhere,
and how its outcome is named and kept in the resume file.

Each trial builds a fresh skill and a fresh rig seeded with the trial's seed, so where it runs
(this process, a local Ray worker, a cluster node) and what ran before it there change nothing.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

from handsdk.controllers import Controller
from handsdk.evaluation.trials import Trial
from handsdk.sim.tasks import Outcome
from handsdk.skills.base import Skill
from handsdk.skills.postures import Postures, postures_name
from handsdk.skills.postures.cache import ObjectSpec
from handsdk.sweeps import SweepCodec

if TYPE_CHECKING:
    from handsdk.rig import Rig

TrialFunction = Callable[[Trial, Skill, Postures, ObjectSpec, float, "Callable[[Rig], None] | None"], Outcome]


@dataclass(frozen=True)
class TrialRunner:
    """Runs one planned trial: its controller's skill on its object's postures, on a fresh rig.

    ``watch`` sees each trial's rig before the episode (a live view); it cannot travel to another
    process, so a watched evaluation runs in this one.
    """

    run_trial: TrialFunction  # protocols.run_trial: one episode on a fresh rig
    controllers: Mapping[str, Controller]  # by label
    postures: Mapping[str, Postures]  # by postures name
    objects: Mapping[str, ObjectSpec]  # by object name
    encoder_error: float = 0.0
    watch: Callable[[Rig], None] | None = None

    def postures_of(self, trial: Trial) -> Postures:
        return self.postures[postures_name(trial.object, trial.task)]

    def __call__(self, trial: Trial) -> Outcome:
        p = self.postures_of(trial)
        skill = self.controllers[trial.controller].make_skill(p)
        return self.run_trial(trial, skill, p, self.objects[trial.object], self.encoder_error, self.watch)

    def codec(self) -> SweepCodec[Trial, Outcome]:
        """Trials named by their plan and postures, outcomes kept as their fields."""

        def key(trial: Trial) -> str:
            return json.dumps([trial.protocol, trial.controller, trial.task, trial.object, list(trial.offset),
                               trial.seed, self.postures_of(trial).digest(), self.encoder_error])

        return SweepCodec(key=key, encode=dataclasses.asdict, decode=Outcome.from_record)
