"""``collect(config)`` and ``rollouts(config)``: demonstrations and DAgger rollouts for every task
of one object, as ``handsdk collect`` and ``handsdk rollouts`` run them (the commands only fill a
:class:`CollectRun` or :class:`RolloutsRun` and print the reports).

>>> CollectRun(out="demos", tasks=("push",), trials=2).object
'sphere_40'

Both write one folder of episodes per task under ``out``, the postures they ran on that do not
ship (``out/postures/``, which training on correction targets reads back) and a JSON summary of
the reports (``collection.json``, ``rollouts.json``). Every task's postures are found (shipped,
given as files, or designed) before any episode is written.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Literal, TypeVar

from pydantic import BaseModel, ConfigDict, Field, field_validator

from handsdk.demonstrations.collect import CollectionReport, write_reports
from handsdk.demonstrations.dagger import RolloutReport
from handsdk.interfaces.errors import ConfigurationError
from handsdk.sim.config import MAX_ENCODER_ERROR
from handsdk.skills.grasp import GRASP_FORCE
from handsdk.skills.postures import Postures
from handsdk.sweeps import SweepCodec, SweepOptions, run_sweep

Task = str | float  # twist, push, translate, or a task parameter in [-1, 1]
R = TypeVar("R")


class _TrialsRun(BaseModel):
    """What collections and rollouts share: where, which tasks and object, which offsets."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    out: Path = Field(description="folder for the episodes (one sub-folder per task)")
    tasks: tuple[Task, ...] = Field(("twist", "push"), description="twist, push, translate or numbers in [-1, 1]")
    object: str = Field("sphere_40", description="<shape>_<mm> or <shape>:<mm>")
    postures: tuple[Path, ...] = Field((), description="postures files used instead of those they name")
    grasp_force: float | None = Field(GRASP_FORCE, gt=0, description="N each pad is pressed to before the"
                                      " stage lets go (None: the start as solved)")
    half_width: float = Field(0.005, ge=0, description="m, random offsets uniform in +-this in x and y")
    centre: tuple[float, float] = Field((0.0, 0.0), description="m, the offsets' centre")
    seed: int = Field(0, description="task k draws its offsets from seed + 1000 k")
    encoder_error: float = Field(0.0, ge=0, le=MAX_ENCODER_ERROR, description="rad, simulated encoder error")
    quiet: bool = Field(False, description="no progress bar")
    sweep: SweepOptions = Field(default_factory=SweepOptions, description="where the tasks run (Ray workers, a"
                                " cluster) and the file that resumes a stopped run")

    @field_validator("object")
    @classmethod
    def _known_object(cls, name: str) -> str:
        from handsdk.skills.postures.cache import ObjectSpec

        return ObjectSpec.parse(name).name

    @field_validator("tasks")
    @classmethod
    def _known_tasks(cls, tasks: tuple[Task, ...]) -> tuple[Task, ...]:
        from handsdk.skills.base import task_parameter

        for task in tasks:
            task_parameter(task)
        return tasks


class CollectRun(_TrialsRun):
    """Demonstrations: ``trials`` successful trials per task (kept failures aside)."""

    trials: int = Field(30, ge=1, description="successful trials per task (seeds: 30)")
    demonstrator: Literal["adaptive", "servo", "interpolation", "learned"] = Field(
        "adaptive", description="handsdk.demonstrations.collect's demonstrators")
    controller: str | None = Field(None, description="the learned demonstrator's network (pretrained:NAME, a stem)")
    keep_failures: bool = Field(False, description="also keep unsuccessful trials")


class RolloutsRun(_TrialsRun):
    """DAgger: ``trials`` grasped rollouts per task of a learner, labelled by an expert map."""

    controller: str = Field(description="the learner: pretrained:NAME or a saved network's stem")
    expert: str = Field("pretrained-map", description="a correction map's stem, or pretrained-map")
    trials: int = Field(100, ge=1, description="grasped rollouts per task")
    mix: float = Field(0.0, ge=0, le=1, description="weight of the expert's target in the commanded one")


def _postures(run: _TrialsRun) -> dict[Task, Postures]:
    """Every task's postures (files, shipped, else designed), checked to have its goal."""
    from handsdk.skills.postures.cache import ObjectSpec, PostureCache

    cache = PostureCache(files=run.postures, grasp_force=run.grasp_force)
    obj = ObjectSpec.parse(run.object)
    postures = {task: cache.get(obj, task) for task in run.tasks}
    for task, p in postures.items():  # a cube has a push goal and no twist goal
        p.check_task(task)
    return postures


def _keep(out: Path, postures: dict[Task, Postures]) -> None:
    from handsdk.data.features import keep_postures

    for kept in {p.name: p for p in postures.values()}.values():  # training needs the designed motion
        keep_postures(out, kept)


def _task_codec(run: _TrialsRun, report: Callable[..., R]) -> SweepCodec[tuple[int, Task], R]:
    """A collection's tasks as a sweep's trials, named by task and seed (a task's trials depend on
    each other: the adaptive demonstrator starts from earlier successes, and a task runs until
    enough succeed). A resumed run keeps the episodes of the tasks it finished."""
    def key(job: tuple[int, Task]) -> str:
        k, task = job
        return json.dumps([str(task), run.seed + 1000 * k, run.object])

    return SweepCodec(key=key, encode=lambda r: dict(vars(r)), decode=lambda fields: report(**fields))


def collect(run: CollectRun) -> list[CollectionReport]:
    """Record demonstrations of every task (one folder each under ``run.out``).

    Raises:
        ConfigurationError: a controller with a demonstrator other than ``learned`` (or none with
            it), postures without a task's goal, or none that can be designed.
    """
    from handsdk.controllers import policy
    from handsdk.demonstrations.collect import collect as collect_task
    from handsdk.skills.postures.cache import ObjectSpec

    if (run.demonstrator == "learned") != (run.controller is not None):
        raise ConfigurationError("a controller (--controller: the network) goes with the learned demonstrator"
                                 " (--demonstrator learned), and it needs one")
    learner = None if run.controller is None else policy(run.controller)
    postures = _postures(run)
    _keep(run.out, postures)
    obj = ObjectSpec.parse(run.object).config()
    bars = False if run.quiet or run.sweep.uses_ray else None

    def one_task(job: tuple[int, Task]) -> CollectionReport:
        k, task = job
        return collect_task(run.out / str(task), postures[task], str(task), obj, trials=run.trials,
                            seed=run.seed + 1000 * k, half_width=run.half_width, centre=run.centre,
                            keep_failures=run.keep_failures, progress=bars, demonstrator=run.demonstrator,
                            learner=learner, encoder_error=run.encoder_error)

    reports = run_sweep(list(enumerate(run.tasks)), one_task, _task_codec(run, CollectionReport), run.sweep,
                        desc="handsdk collect", unit="tasks", quiet=run.quiet)
    write_reports(run.out / "collection.json", [r.__dict__ for r in reports])
    return reports


def rollouts(run: RolloutsRun) -> list[RolloutReport]:
    """Record the learner's rollouts of every task, labelled by the expert.

    Raises:
        ConfigurationError: a learner or expert that does not load, an expert without a map for
            a task, postures without a task's goal.
    """
    from handsdk.controllers import PRETRAINED_MAP, policy
    from handsdk.demonstrations.dagger import collect_rollouts
    from handsdk.skills.base import task_parameter
    from handsdk.skills.correction_map import load_correction_maps, shipped_map
    from handsdk.skills.postures.cache import ObjectSpec

    learner = policy(run.controller)
    maps, _, _ = load_correction_maps(shipped_map() if run.expert == PRETRAINED_MAP else run.expert)
    missing = [t for t in run.tasks if task_parameter(t) not in maps]
    if missing:
        raise ConfigurationError(f"the expert {run.expert} has no map for {missing} (it has task parameters"
                                 f" {sorted(maps)})")
    postures = _postures(run)
    _keep(run.out, postures)
    obj = ObjectSpec.parse(run.object).config()
    bars = False if run.quiet or run.sweep.uses_ray else None

    def one_task(job: tuple[int, Task]) -> RolloutReport:
        k, task = job
        return collect_rollouts(run.out / str(task), postures[task], str(task), obj, learner,
                                maps[task_parameter(task)], trials=run.trials, seed=run.seed + 1000 * k,
                                mix=run.mix, progress=bars, half_width=run.half_width, centre=run.centre,
                                encoder_error=run.encoder_error)

    reports = run_sweep(list(enumerate(run.tasks)), one_task, _task_codec(run, RolloutReport), run.sweep,
                        desc="handsdk rollouts", unit="tasks", quiet=run.quiet)
    write_reports(run.out / "rollouts.json",
                  [{**r.__dict__, "learner": run.controller, "expert": run.expert} for r in reports])
    return reports
