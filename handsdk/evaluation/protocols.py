"""The papers' evaluation protocols in simulation, for any controller beside interpolation control.

=============== ===================================================== ==========================
protocol        what                                                  source
=============== ===================================================== ==========================
success         N >= 10 trials from random initial offsets, uniform   seed 001 Table II,
                in a square of ``half_width`` in the stage's x-y      seed 002 Table II
                plane, per controller, task and object
grid            every position of a 2.5 mm grid, 3 trials each        seed 002 Fig. 6 and
                (different seeds); counts the 3/3 positions           Sec. V-A
sweep           task parameter -1, -0.5, 0, 0.5, 1, N trials each     seed 002 Table III
untrained       the success protocol on objects a controller was      seed 001 Sec. V-D,
objects         not trained on (``EvalConfig.objects``)               Table IV
=============== ===================================================== ==========================

Every trial is one :func:`~handsdk.sim.tasks.episode.run_episode` on a fresh MuJoCo rig (seeded
per trial), judged from ground truth (:class:`~handsdk.sim.tasks.pinch.PinchTask`). The offsets of the
success and sweep protocols are drawn once from ``seed``, so every controller, task and object
sees the same initial positions and the comparison is paired. Postures for objects other than
the shipped ones are designed once (:func:`handsdk.skills.postures.design.design`) and cached
as JSON. :mod:`handsdk.evaluation.report` writes the tables and pictures.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
from pydantic import BaseModel, ConfigDict, Field, field_validator

from handsdk.controllers import (  # noqa: F401  (the names evaluations and their tests use)
    Controller,
    SkillOptions,
    correction_map_controller,
    interpolation_controller,
    learned_controller,
    object_label,
    pretrained_controllers,
    resolve_all,
    saved_controller,
)
from handsdk.evaluation.baseline import reuse_baseline
from handsdk.evaluation.sweep import TrialRunner
from handsdk.evaluation.trials import BASELINE, TaskSpec, Trial, task_label
from handsdk.interfaces.errors import ConfigurationError
from handsdk.rig import Rig
from handsdk.sim.config import MAX_ENCODER_ERROR
from handsdk.sim.tasks import JudgeName, Outcome, rejudge, run_episode, trial_rig_config
from handsdk.skills.base import PUSH, TWIST, Skill, task_parameter
from handsdk.skills.postures import Postures, postures_name
from handsdk.skills.postures.cache import ObjectSpec, PostureCache
from handsdk.skills.postures.design import PostureDesignError
from handsdk.sweeps import SweepOptions, run_sweep

logger = logging.getLogger(__name__)

SWEEP = (-1.0, -0.5, 0.0, 0.5, 1.0)  # seed 002 Table III
GRID_STEP = 0.0025  # m, seed 002 Sec. V-A: "modified in steps of 2.5 mm"
GRID_REPEATS = 3  # seed 002 Fig. 6: "three out of three times"
MIN_TRIALS = 10  # seed 001 and 002 Table II: 10 trials per cell


# ------------------------------------------------------------------------------ controllers
# Named by the controller vocabulary of every command, resolved in one place (handsdk.controllers).

EvalController = Controller
resolve_controllers = resolve_all


# ---------------------------------------------------------------------------- configuration


class EvalConfig(BaseModel):
    """Which protocols run, and how many trials each (lengths in m)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    tasks: tuple[TaskSpec, ...] = Field((TWIST, PUSH), description="task parameters of success and grid, "
                                        "or 'translate'")
    objects: tuple[str, ...] = Field(("sphere_40",), description="<shape>_<mm>; the first is the grid's "
                                     "and the sweep's object")
    trials: int = Field(MIN_TRIALS, ge=0, description="success trials per controller, task and object")
    half_width: float = Field(0.005, ge=0, description="m, half-width of the square random offsets "
                              "are drawn from (success and sweep)")
    centre: tuple[float, float] = Field((0.0, 0.0), description="m, stage x, y of that square's centre "
                                        "(off zero: aimed at a corner where a controller fails)")
    grid_half_width: float | None = Field(None, ge=0, description="m; the grid spans +-this in x and y; "
                                          "None: no grid")
    grid_step: float = Field(GRID_STEP, gt=0, description="m")
    grid_repeats: int = Field(GRID_REPEATS, ge=1, description="trials per grid position")
    sweep: tuple[float, ...] = Field((), description="task parameters of the sweep; empty: no sweep")
    sweep_trials: int = Field(MIN_TRIALS, ge=1)
    seed: int = Field(0, description="draws the offsets and seeds every trial's simulation")
    encoder_error: float = Field(0.0, ge=0, le=MAX_ENCODER_ERROR, description="rad: the simulated joints' links "
                                 "miss their encoders by up to this (SensorEffects.encoder_error)")
    judge: JudgeName = Field("full", description="whose verdict is success: 'full' (contacts and the fingertips'"
                             " arrangement, handsdk.sim.tasks.grasp_judge) or 'contacts'; the report shows both")

    @property
    def square(self) -> str:
        """The random offsets' square, in words."""
        x, y = (v * 1e3 for v in self.centre)
        return f"+-{self.half_width * 1e3:.2f} mm" + ("" if (x, y) == (0, 0) else f" about ({x:+.2f}, {y:+.2f}) mm")

    def in_square(self, offset: Sequence[float]) -> bool:
        """Whether a stage offset (m) lies in the random offsets' square."""
        return max(abs(offset[0] - self.centre[0]), abs(offset[1] - self.centre[1])) <= self.half_width + 1e-9

    @field_validator("tasks")
    @classmethod
    def _known_tasks(cls, tasks: tuple[TaskSpec, ...]) -> tuple[TaskSpec, ...]:
        """Names become task parameters, except translate (its own postures)."""
        return tuple(t if t == "translate" else task_parameter(t) for t in tasks)


def random_offsets(n: int, half_width: float, seed: int,
                   centre: tuple[float, float] = (0.0, 0.0)) -> npt.NDArray[np.float64]:
    """(n, 3) m: x, y uniform in ``centre`` +- ``half_width``, z = 0 (stage frame)."""
    rng = np.random.default_rng(seed)
    out = np.zeros((n, 3))
    out[:, :2] = np.asarray(centre) + rng.uniform(-half_width, half_width, size=(n, 2))
    return out


def grid_axis(half_width: float, step: float = GRID_STEP) -> npt.NDArray[np.float64]:
    """Grid coordinates, m, symmetric about 0: ``-k*step ... 0 ... k*step`` within half_width."""
    k = int(np.floor(half_width / step + 1e-9))
    return np.arange(-k, k + 1, dtype=np.float64) * step


# ----------------------------------------------------------------------------------- trials


@dataclass
class Results:
    """Everything an evaluation produced; :mod:`handsdk.evaluation.report` turns it into files."""

    config: EvalConfig
    controllers: list[EvalController]
    outcomes: list[Outcome] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    grasp_force: float | None = None  # N the close pressed to where the postures set none (PostureCache)

    def select(self, protocol: str, **match: object) -> list[Outcome]:
        return [o for o in self.outcomes if o.extra.get("protocol") == protocol
                and all(o.extra.get(k, getattr(o, k, None)) == v for k, v in match.items())]


def plan(config: EvalConfig, controllers: Sequence[EvalController]) -> tuple[list[Trial], list[str]]:
    """All trials of the configured protocols, and notes on what was left out and why."""
    trials: list[Trial] = []
    skipped: list[str] = []
    offsets = random_offsets(max(config.trials, config.sweep_trials), config.half_width, config.seed, config.centre)
    first = config.objects[0] if config.objects else None
    for c in controllers:
        for task in config.tasks:
            if not c.runs(task):
                skipped.append(f"{c.label}: trained on {', '.join(c.trained_tasks)} only, not {task_label(task)}")
                continue
            for obj in config.objects:
                trials += [Trial("success", c.label, task, obj, _xyz(offsets[i]), config.seed * 100_000 + i)
                           for i in range(config.trials)]
            if config.grid_half_width is not None and first is not None:
                axis = grid_axis(config.grid_half_width, config.grid_step)
                trials += [Trial("grid", c.label, task, first, (float(x), float(y), 0.0),
                                 config.seed * 100_000 + 50_000 + r)
                           for y in axis for x in axis for r in range(config.grid_repeats)]
        if config.sweep and first is not None:
            if not c.reads_task:
                skipped.append(f"{c.label}: reads no task parameter, no sweep")
                continue
            trials += [Trial("sweep", c.label, float(t), first, _xyz(offsets[i]), config.seed * 100_000 + i)
                       for t in config.sweep for i in range(config.sweep_trials)]
    return trials, skipped


def _xyz(v: npt.ArrayLike) -> tuple[float, float, float]:
    a = np.asarray(v, dtype=float)
    return (float(a[0]), float(a[1]), float(a[2]))


def run_trial(trial: Trial, skill: Skill, postures: Postures, obj: ObjectSpec, encoder_error: float = 0.0,
              watch: Callable[[Rig], None] | None = None) -> Outcome:
    """One episode on a fresh rig seeded with ``trial.seed`` (with ``encoder_error``, rad, as
    :class:`EvalConfig`'s); the outcome carries the trial's protocol, object and seed in ``extra``.
    ``watch`` sees the rig before the episode (a live view, :mod:`handsdk.viz`)."""
    with Rig.from_config(trial_rig_config(trial.seed, obj.config(), encoder_error)) as rig:
        if watch is not None:
            watch(rig)
        outcome = run_episode(rig, skill, postures, trial.task, trial.offset)
    # extra["task"] names the task as planned (select() matches it before Outcome.task, which is
    # the task parameter: 0 for translate and for the sweep's midpoint alike)
    return dataclasses.replace(
        outcome, controller=trial.controller,
        extra={**outcome.extra, "protocol": trial.protocol, "object": trial.object, "seed": trial.seed,
               "task": trial.task, "postures": postures.digest()},
    )


def _why_not(postures: Postures, task: str | float) -> str | None:
    """Why ``task`` does not run on ``postures`` (no goal for it), or None when it does."""
    try:
        postures.check_task(task)
    except ConfigurationError as err:
        return str(err)
    return None


def evaluate(
    controllers: Sequence[EvalController],
    config: EvalConfig | None = None,
    *,
    postures: PostureCache | None = None,
    baseline: Sequence[Outcome] | None = None,
    quiet: bool = False,
    on_outcome: Callable[[Outcome], None] | None = None,
    sweep: SweepOptions | None = None,
    watch: Callable[[Rig], None] | None = None,
) -> Results:
    """Run the configured protocols for every controller.

    Args:
        controllers: from :func:`resolve_controllers`; interpolation control is the baseline.
        config: which protocols and how many trials (default: the success protocol, 10 trials).
        postures: where designed postures are cached (default: in memory only).
        baseline: interpolation control's outcomes from an earlier evaluation
            (:func:`handsdk.evaluation.baseline.load_baseline`), taken instead of running it:
            interpolation joins the controllers, and its planned trials must all be in there
            (checked before any episode runs).
        quiet: no progress bar (it is also off when stderr is not a terminal).
        on_outcome: called after every episode run (a log line, a live table).
        sweep: where the trials run (Ray workers, a cluster) and the file that resumes a
            stopped run (:mod:`handsdk.sweeps`; default: in this process, no file).
        watch: sees every trial's rig before its episode (a live view; in this process only).

    Raises:
        ConfigurationError: ``baseline`` lacks a planned trial or ran it on other postures, or
            interpolation is among ``controllers`` as well.
    """
    if baseline is not None:
        if any(c.label == BASELINE for c in controllers):
            raise ConfigurationError(f"{BASELINE} is both a controller and the reused baseline")
        controllers = [interpolation_controller(), *controllers]
    config = config or EvalConfig.model_validate({})
    if 0 < config.trials < MIN_TRIALS:
        logger.warning("%d trials per cell; the seeds' Table II uses %d", config.trials, MIN_TRIALS)
    objects = {name: ObjectSpec.parse(name) for name in config.objects}
    cache = postures or PostureCache()
    results = Results(config, list(controllers), grasp_force=cache.grasp_force)
    trials, results.skipped = plan(config, controllers)
    designed: dict[str, Postures | None] = {}  # by postures name
    # one task per postures file the plan needs: translate's, and the twist-push axis's
    motions = {"translate" if t == "translate" else TWIST for t in config.tasks}
    motions |= {TWIST} if config.sweep else set()
    for name, obj in objects.items():
        for task in motions:
            postures_key = postures_name(name, task)
            try:
                designed[postures_key] = cache.get(obj, task)
            except PostureDesignError as err:
                designed[postures_key] = None
                results.skipped.append(f"{postures_key}: no postures ({err})")
                logger.warning("%s: no postures, its trials are skipped (%s)", postures_key, err)
    by_label = {c.label: c for c in controllers}
    unrunnable: dict[tuple[str, TaskSpec], str | None] = {}  # (object, task): why not, None if it runs
    for object_name, task in dict.fromkeys((t.object, t.task) for t in trials):  # each once, in order
        p = designed[postures_name(object_name, task)]
        unrunnable[object_name, task] = "no postures" if p is None else _why_not(p, task)
        if p is not None and unrunnable[object_name, task]:
            results.skipped.append(f"{object_name} {task_label(task)}: {unrunnable[object_name, task]}")
    runnable = [t for t in trials if unrunnable[t.object, t.task] is None]
    usable = {name: p for name, p in designed.items() if p is not None}  # every runnable trial's
    if baseline is not None:
        digests = {(o, task): usable[postures_name(o, task)].digest()
                   for o, task in unrunnable if unrunnable[o, task] is None}  # once per postures, not per trial
        reused = reuse_baseline([t for t in runnable if t.controller == BASELINE], baseline, digests,
                                config.encoder_error)
        results.outcomes += [rejudge(o, config.judge) for o in reused.values()]  # raises before any episode
        runnable = [t for t in runnable if t not in reused]
    if watch is not None and sweep is not None and sweep.uses_ray:
        raise ConfigurationError("a watched evaluation (--view) runs in this process: leave out --workers"
                                 " and --ray-address")
    runner = TrialRunner(run_trial, by_label, usable, objects, config.encoder_error, watch)
    asked = config.judge  # the episodes judge with the default; every outcome is judged as asked

    def judged(o: Outcome) -> Outcome:
        return rejudge(o, asked)

    outcomes = run_sweep(runnable, runner, runner.codec(), sweep, desc="handsdk eval", unit="episodes",
                         quiet=quiet, on_result=None if on_outcome is None else lambda o: on_outcome(judged(o)))
    results.outcomes += [judged(o) for o in outcomes]
    return results
