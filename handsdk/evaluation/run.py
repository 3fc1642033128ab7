"""``evaluate(config)``: controllers named in the controller vocabulary (:mod:`handsdk.controllers`)
through the papers' protocols, interpolation control beside them, as ``handsdk eval`` runs it
(the command only fills an :class:`EvaluationRun` and prints the report); ``ceiling(config)``:
the demonstrations' own corrections on the offsets ``handsdk eval`` draws, the bound on cloning
them, as ``handsdk ceiling`` runs it.

>>> run = EvaluationRun(controllers=("interpolation",), protocol={"tasks": ("push",), "trials": 1})
>>> run.protocol.tasks, run.baseline
((1.0,), True)
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from handsdk.controllers import BASELINE, SkillOptions, resolve_all
from handsdk.evaluation.protocols import EvalConfig, Results
from handsdk.evaluation.protocols import evaluate as run_protocols
from handsdk.interfaces.errors import ConfigurationError
from handsdk.sim.config import MAX_ENCODER_ERROR
from handsdk.sim.tasks import Outcome
from handsdk.skills.grasp import GRASP_FORCE
from handsdk.skills.grip_reflex import GRIP_FLOOR
from handsdk.skills.postures.cache import PostureCache
from handsdk.sweeps import SweepOptions

if TYPE_CHECKING:
    from handsdk.rig import Rig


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
    sweep: SweepOptions = Field(default_factory=SweepOptions, description="where the trials run (Ray workers, a"
                                " cluster) and the file that resumes a stopped run")


@dataclass(frozen=True)
class Evaluation:
    """What :func:`evaluate` ran and wrote."""

    results: Results
    written: list[Path]  # under ``out``; empty without one
    unused_postures: list[str]  # postures files' names no trial ran on (a file for another object)


def evaluate(run: EvaluationRun, on_outcome: Callable[[Outcome], None] | None = None,
             watch: Callable[[Rig], None] | None = None) -> Evaluation:
    """Resolve the controllers, run the protocols, write the report where ``run.out`` says;
    ``watch`` sees every trial's rig (a live view, :mod:`handsdk.viz`).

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
                            on_outcome=on_outcome, sweep=run.sweep, watch=watch)
    written = [] if run.out is None else write_report(results, run.out)
    return Evaluation(results, written, postures.unused)


class CeilingRun(BaseModel):
    """The demonstrations' corrections replayed at the located offset: the bound on cloning them."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    data: tuple[Path, ...] = Field(min_length=1, description="folders of demonstrations (handsdk collect)")
    tasks: tuple[str, ...] = Field(("twist", "push"), description="twist, push, translate or numbers in [-1, 1]")
    object: str = Field("sphere_40", description="<shape>_<mm> or <shape>:<mm>")
    postures: tuple[Path, ...] = Field((), description="postures files used instead of those they name")
    grasp_force: float | None = Field(GRASP_FORCE, gt=0, description="N, as the evaluations close")
    trials: int = Field(20, ge=1, description="random offsets per task (as handsdk eval draws them)")
    half_width: float = Field(0.005, ge=0, description="m, the random offsets' square")
    grid_half_width: float | None = Field(None, ge=0, description="m: every 2.5 mm grid position instead")
    seed: int = Field(0, description="the offsets' seed, as handsdk eval --seed")
    offset_errors: tuple[float, ...] = Field((0.0,), description="m, s.d. of the error on the located offset")
    neighbours: int = Field(4, ge=1, description="nearest demonstrations blended")
    encoder_error: float = Field(0.0, ge=0, le=MAX_ENCODER_ERROR, description="rad, simulated encoder error")
    estimate: bool = Field(False, description="also locate the object from the start grasp's sensors")
    save: Path | None = Field(None, description="save the maps and the estimator as this stem")


@dataclass
class CeilingTable:
    """Success of the grasped trials per way of locating the object (rows) and task (columns)."""

    where: str  # the offsets, in words
    demonstrations: dict[str, int]  # per task
    rows: list[tuple[str, list[tuple[int, int]]]] = field(default_factory=list)  # (label, (successes, grasped))
    records: list[dict[str, Any]] = field(default_factory=list)  # every outcome, for JSON
    saved: tuple[Path, ...] = ()


def ceiling(run: CeilingRun) -> CeilingTable:
    """Run the demonstrations' correction maps at the located offsets.

    Raises:
        ConfigurationError: no demonstrations of a task in the folders, postures without a
            task's goal.
    """
    import json

    import numpy as np

    from handsdk.data.episode import open_episodes
    from handsdk.demonstrations.ceiling import ceiling_outcomes
    from handsdk.evaluation.protocols import grid_axis, random_offsets
    from handsdk.skills.base import task_parameter
    from handsdk.skills.correction_map import CorrectionMap, OffsetEstimator, Sources, save_correction_maps
    from handsdk.skills.postures.cache import ObjectSpec, PostureCache

    obj = ObjectSpec.parse(run.object)
    # read once: every task's map and the estimator are built from the same episodes (none: hand
    # on the folders, so that the error names them)
    episodes: Sources = [ep for root in run.data for ep in open_episodes(root)] or list(run.data)
    maps = {t: CorrectionMap.from_episodes(episodes, t, run.neighbours) for t in run.tasks}
    estimator = OffsetEstimator.fit(episodes) if run.estimate or run.save else None
    cache = PostureCache(files=run.postures, grasp_force=run.grasp_force)  # translate: its own postures
    if run.grid_half_width is None:
        offsets = random_offsets(run.trials, run.half_width, run.seed)
        where = f"seed {run.seed}, +-{run.half_width * 1000:g} mm"
    else:
        axis = grid_axis(run.grid_half_width)
        offsets = np.array([(x, y, 0.0) for y in axis for x in axis])
        where = f"2.5 mm grid over +-{run.grid_half_width * 1000:g} mm"
    table = CeilingTable(where, {t: len(m.places) for t, m in maps.items()})
    located_by: list[tuple[str, float, OffsetEstimator | None]] = [
        (f"{e * 1000:g}", e, None) for e in run.offset_errors]
    located_by += [("estimated from the sensors", 0.0, estimator)] if run.estimate and estimator else []
    for label, error, est in located_by:
        cells = []
        for task, correction_map in maps.items():
            outcomes = ceiling_outcomes(correction_map, cache.get(obj, task), task, offsets, obj.config(),
                                        offset_error=error, seed=run.seed, estimator=est,
                                        encoder_error=run.encoder_error)
            grasped = [o for o in outcomes if o.grasped]
            cells.append((sum(o.success for o in grasped), len(grasped)))
            table.records += [{**json.loads(o.to_json()), "task_name": task} for o in outcomes]
        table.rows.append((label, cells))
    if run.save is not None and estimator is not None:  # fitted whenever save is given
        source = f"handsdk ceiling --data {' '.join(map(str, run.data))} --neighbours {run.neighbours}"
        table.saved = save_correction_maps(run.save, {task_parameter(t): m for t, m in maps.items()}, estimator,
                                           source)
    return table
