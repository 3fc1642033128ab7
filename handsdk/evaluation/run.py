"""``evaluate(config)``: controllers named in the controller vocabulary (:mod:`handsdk.controllers`)
through the papers' protocols, interpolation control beside them, as ``handsdk eval`` runs it
(the command only fills an :class:`EvaluationRun` and prints the report).

>>> run = EvaluationRun(controllers=("interpolation",), protocol={"tasks": ("push",), "trials": 1})
>>> run.protocol.tasks, run.baseline
(('push',), True)
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from handsdk.controllers import BASELINE, SkillOptions, resolve_all
from handsdk.evaluation.protocols import EvalConfig, Results
from handsdk.evaluation.protocols import evaluate as run_protocols
from handsdk.interfaces.errors import ConfigurationError
from handsdk.sim.tasks import Outcome
from handsdk.skills.grasp import GRASP_FORCE
from handsdk.skills.grip_reflex import GRIP_FLOOR
from handsdk.skills.postures.cache import PostureCache


def default_postures_cache() -> Path:
    """Where designed postures are kept between evaluations: ``$XDG_CACHE_HOME/handsdk/postures``."""
    root = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(root) / "handsdk" / "postures"


class EvaluationRun(BaseModel):
    """Which controllers, with which skill options, through which protocols."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    controllers: tuple[str, ...] = Field(("pretrained",), description="names of the controller vocabulary")
    baseline: bool = Field(True, description="add interpolation control for comparison")
    baseline_from: Path | None = Field(None, description="take interpolation control's episodes from an earlier"
                                       " run's output folder instead (same objects, tasks, offsets, postures)")
    keep_squeeze: Literal["off", "on", "both"] = Field(
        "off", description="learned skills add the start grasp's PD offset; both: each with and without")
    soft_start: float | None = Field(None, ge=0, description="s learned skills fade in over (None: their default)")
    grip_floor: float | None = Field(GRIP_FLOOR, gt=0, description="N of the grip reflex under networks that"
                                     " read the taxels (None: off)")
    protocol: EvalConfig = Field(default_factory=EvalConfig, description="the protocols and their trials")
    postures: tuple[Path, ...] = Field((), description="postures files used instead of those they name")
    grasp_force: float | None = Field(GRASP_FORCE, gt=0, description="N each pad is pressed to before the stage"
                                      " lets go (None: the start as solved)")
    postures_cache: Path | None = Field(default_factory=default_postures_cache,
                                        description="folder of designed postures (None: designed every run)")
    out: Path | None = Field(None, description="write report.md, results.json, outcomes.jsonl, grid_*.png here")
    quiet: bool = Field(False, description="no progress bar")


@dataclass(frozen=True)
class Evaluation:
    """What :func:`evaluate` ran and wrote."""

    results: Results
    written: list[Path]  # under ``out``; empty without one
    unused_postures: list[str]  # postures files' names no trial ran on (a file for another object)


def evaluate(run: EvaluationRun, on_outcome: Callable[[Outcome], None] | None = None) -> Evaluation:
    """Resolve the controllers, run the protocols, write the report where ``run.out`` says.

    Raises:
        ConfigurationError: an unknown controller name, a baseline to reuse that contradicts the
            run (or goes with ``baseline=False`` or with interpolation among the controllers),
            postures that do not load.
    """
    from handsdk.evaluation.baseline import load_baseline
    from handsdk.evaluation.report import write_report

    names = list(run.controllers)
    if run.baseline_from is not None and (not run.baseline or BASELINE in names):
        raise ConfigurationError("a reused baseline (--baseline-from) takes interpolation control's episodes:"
                                 " leave out --no-baseline and --controller interpolation")
    if run.baseline and run.baseline_from is None and BASELINE not in names:
        names.insert(0, BASELINE)
    options = SkillOptions(keep_squeeze=run.keep_squeeze == "on", soft_start=run.soft_start,
                           grip_floor=run.grip_floor)
    controllers = resolve_all(names, options)
    if run.keep_squeeze == "both":
        controllers += resolve_all([n for n in names if n != BASELINE],
                                   dataclasses.replace(options, keep_squeeze=True))
    baseline = None if run.baseline_from is None else load_baseline(run.baseline_from)
    postures = PostureCache(run.postures_cache, files=run.postures, grasp_force=run.grasp_force)
    results = run_protocols(controllers, run.protocol, postures=postures, baseline=baseline, quiet=run.quiet,
                            on_outcome=on_outcome)
    written = [] if run.out is None else write_report(results, run.out)
    return Evaluation(results, written, postures.unused)
