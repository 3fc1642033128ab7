"""``train(config)``: one controller trained from recorded episodes and saved, as ``handsdk train``
runs it (the command only fills a :class:`TrainRun` and prints the result).

>>> run = TrainRun(synthetic=True, arch="seed001-I", training={"epochs": 1})
>>> run.arch, run.out.name
('seed001-I', 'train')

A fine-tune (``init``) keeps the initial network's architecture, network arguments, joint target
and normalisation, so its inputs mean what they meant. With ``distil``, the episodes under those
folders learn the ``teacher``'s (default: the initial network's) joint predictions instead of
their recorded labels.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from handsdk.interfaces.errors import ConfigurationError
from handsdk.training.config import PresetName, TrainConfig, preset

logger = logging.getLogger(__name__)

JointTarget = Literal["measured", "commanded", "correction", "goal_correction"]


class TrainRun(BaseModel):
    """What to train on, what to train and where to write it."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    data: tuple[Path, ...] = Field((), description="episode folders or files")
    synthetic: bool = Field(False, description="tiny synthetic data instead (a smoke test)")
    arch: str = Field("seed002-III", description="architecture (handsdk.models.registry)")
    preset: PresetName = Field("quick", description="training preset (handsdk.training.config)")
    training: dict[str, Any] = Field(default_factory=dict, description="TrainConfig fields over the preset's")
    tasks: tuple[str, ...] | None = Field(None, description="only episodes of these tasks (None: all)")
    val_fraction: float = Field(0.4, ge=0, lt=1, description="trials per task held out (seed 002: 12/30)")
    every: int = Field(1, ge=1, description="recurrent: keep every n-th step (1: 100 Hz)")
    max_steps: int | None = Field(None, ge=1, description="train on the first steps of each trial only")
    cut_lost_grasps: bool = Field(False, description="end dropped DAgger rollouts where their grasp was lost")
    min_joint_distance: float | None = Field(None, ge=0, description="feed-forward: subsample near-duplicate steps")
    joint_target: JointTarget = Field("measured", description="what the joint outputs learn")
    repeat: dict[Path, int] = Field(default_factory=dict, description="folder (one of data) -> times per epoch")
    distil: tuple[Path, ...] = Field((), description="folders (of data) that learn the teacher's joints")
    teacher: str | None = Field(None, description="with distil: the teacher controller (default: init)")
    model_args: dict[str, Any] = Field(default_factory=dict, description="network keyword arguments")
    init: str | None = Field(None, description="fine-tune this saved controller (a stem or pretrained:NAME)")
    seed: int = Field(0, description="seeds the split, the initialisation and the training")
    dtype: Literal["float32", "float16"] = Field("float32", description="of the saved weights")
    out: Path = Field(Path("out/train"), description="writes <out>/<arch>.* and <out>/checkpoints/<arch>/")
    quiet: bool = Field(False, description="no progress bar")


@dataclass(frozen=True)
class Trained:
    """What :func:`train` wrote, and the card's metrics."""

    arch: str
    weights: Path
    card: Path
    metrics: Any  # the card's TrainMetrics


def train(run: TrainRun) -> Trained:
    """Train and save one controller.

    Raises:
        ConfigurationError: no data, options that do not go together, a bad training setting,
            an initial or teacher controller that does not load or does not fit.
    """
    from handsdk.data.normalize import normalizer_from_dict
    from handsdk.models.card import save_controller
    from handsdk.models.registry import architecture, build
    from handsdk.training.trainer import fit, seed_everything

    start = _initial(run.init) if run.init is not None else None
    if start is not None:
        if run.model_args:
            raise ConfigurationError("--model-arg (model_args) does not apply with --init: the network keeps its"
                                     " card's arguments")
        run = run.model_copy(update={"arch": start.card.architecture, "joint_target": start.card.inputs.joint_output})
    if run.training.get("anchor") and start is None:
        raise ConfigurationError("--anchor pulls towards the initial network's weights: give --init")
    recurrent = architecture(run.arch).cls.is_recurrent
    if run.distil and (start is None or not recurrent):
        raise ConfigurationError("--distil needs --init with a recurrent network (the teacher is the initial"
                                 " network, run over whole trials)")
    teacher = _teacher(run, start)
    normalizer = None if start is None else normalizer_from_dict(start.card.normalisation.model_dump())
    train_set, val_set, data = _datasets(run, recurrent, normalizer, teacher)
    model_args = dict(run.model_args)
    if model_args.get("pb_mode") == "trial":
        model_args.setdefault("n_pb", getattr(train_set, "n_episodes", len(train_set)))
    config = training_config(run)
    seed_everything(run.seed)
    model = build(run.arch, **model_args) if start is None else start.model.train()
    result = fit(model, train_set, val_set, config, architecture=run.arch, data=data,
                 out_dir=run.out / "checkpoints" / run.arch, quiet=run.quiet)
    weights, card = save_controller(run.out / run.arch, result.model, result.card, dtype=run.dtype)
    return Trained(run.arch, weights, card, result.card.metrics)


def training_config(run: TrainRun) -> TrainConfig:
    """The preset's settings for the architecture with ``run.training`` over them; the seed is
    the run's.

    Raises:
        ConfigurationError: a setting TrainConfig refuses, naming it.
    """
    try:
        return TrainConfig(**{**preset(run.preset, run.arch).model_dump(), **run.training, "seed": run.seed})
    except ValidationError as err:
        problems = "; ".join(f"{'.'.join(map(str, e['loc']))}: {e['msg']}" for e in err.errors())
        raise ConfigurationError(f"training setting: {problems}") from err


def _initial(init: str) -> Any:
    """The controller a fine-tune starts from (a ``ControllerPolicy``)."""
    from handsdk.models.policy import ControllerPolicy

    policy = ControllerPolicy.load(init)
    card = policy.card
    if card.ensemble:
        raise ConfigurationError(f"--init {init} is an ensemble of {len(card.ensemble)} networks: fine-tune each"
                                 " of them and ensemble the results again (handsdk average --outputs)")
    logger.info("fine-tuning %s (%s, %s joints, its normalisation)", init, card.architecture,
                   card.inputs.joint_output)
    return policy


def _teacher(run: TrainRun, start: Any) -> Any:
    """The network the ``distil`` episodes learn from: ``teacher``, else the initial network."""
    from handsdk.models.policy import ControllerPolicy

    if run.teacher is None:
        return None if start is None else start.model
    if not run.distil:
        raise ConfigurationError("--teacher labels the --distil episodes: name them with --distil")
    teacher = ControllerPolicy.load(run.teacher)
    # its predictions become targets in the student's units: they must mean the same thing
    differ = [field for field in ("architecture", "inputs", "normalisation")
              if getattr(teacher.card, field) != getattr(start.card, field)]
    if differ:
        raise ConfigurationError(f"--teacher {run.teacher} and --init {run.init} differ in their {', '.join(differ)}:"
                                 " a teacher's predictions are targets only for a network that reads and"
                                 " writes what it does")
    logger.info("distilling %s into the episodes under %s", run.teacher, ", ".join(map(str, run.distil)))
    return teacher.model


def _datasets(run: TrainRun, recurrent: bool, normalizer: Any, teacher: Any) -> tuple[Any, Any, Any]:
    """(train, validation, the card's data summary); with ``distil``, the trials under its
    folders take ``teacher``'s joint predictions as targets (in both splits)."""
    from handsdk.training.distillation import TeacherJoints
    from handsdk.training.episodes import (
        episode_datasets,
        episode_objects,
        episode_tasks,
        find_episodes,
        is_under,
        repeat_episodes,
        split_episodes,
    )
    from handsdk.training.synthetic import SyntheticSteps, SyntheticTrials
    from handsdk.training.trainer import summarise

    if run.synthetic:
        kind = SyntheticTrials if recurrent else SyntheticSteps
        synthetic = kind(12, 60, seed=run.seed), kind(6, 60, seed=run.seed + 1)
        return *synthetic, summarise(*synthetic).model_copy(update={"source": "synthetic"})
    if not run.data:
        raise ConfigurationError("no training data: give --data FOLDER... (episodes from handsdk collect) or --synthetic")
    for flag, folders in (("repeat", list(run.repeat)), ("distil", list(run.distil))):
        outside = [str(f) for f in folders if not is_under(f, list(run.data))]
        if outside:
            raise ConfigurationError(f"--{flag} {', '.join(outside)}: not among --data")
    paths = find_episodes(list(run.data), list(run.tasks) if run.tasks else None)
    train_paths, val_paths = split_episodes(paths, run.val_fraction, run.seed)
    objects, tasks = episode_objects(train_paths), episode_tasks(train_paths)  # each episode once
    train_paths = repeat_episodes(train_paths, run.repeat)
    train_set, val_set = episode_datasets(
        train_paths, val_paths, recurrent=recurrent, every=run.every, min_joint_distance=run.min_joint_distance,
        joint_target=run.joint_target, max_steps=run.max_steps, normalizer=normalizer,
        cut_lost_grasps=run.cut_lost_grasps,
    )
    distil = list(run.distil)
    if distil:
        def distilled(split: Any, paths: list[Path]) -> Any:  # a trial is its episode's position in paths
            trials = {i for i, path in enumerate(paths) if is_under(path, distil)}
            return TeacherJoints(split, teacher, trials, quiet=run.quiet)
        train_set = distilled(train_set, train_paths)
        val_set = None if val_set is None else distilled(val_set, val_paths)
    return train_set, val_set, summarise(train_set, val_set).model_copy(
        update={"source": _source(run), "objects": objects, "tasks": tasks, "notes": _notes(run)})


def _source(run: TrainRun) -> str:
    return (" ".join(str(d) for d in run.data)
            + "".join(f" (repeat {root} x{times})" for root, times in run.repeat.items()))


def _notes(run: TrainRun) -> str:
    teacher = "the initial network" if run.teacher is None else run.teacher
    return (f"joint outputs: {run.joint_target} joints"
            + (f"; fine-tuned from {run.init}" if run.init else "")
            + (f"; joint targets under {', '.join(map(str, run.distil))} from {teacher} (distilled)"
               if run.distil else "")
            + ("; dropped rollouts cut where their grasp was lost" if run.cut_lost_grasps else ""))
