"""``handsdk train``: train a controller from recorded episodes and write weights + card.

Examples::

    handsdk train --data out/collect/twist out/collect/push            # seed002-III, quick
    handsdk train --data out/collect/twist --arch seed001-I --task twist
    handsdk train --data out/collect --arch seed002-III --preset paper --device cuda
    handsdk train --synthetic --arch seed002-IV --epochs 5             # smoke test, no data
    handsdk train --data demos rollouts --init pretrained:twist_push --joint-target correction  # DAgger
    handsdk train --data old new --init pretrained:twist_push --distil old  # old keeps the network's own joints
    handsdk train --data d --init pretrained:twist_push --distil d --teacher ens  # one network learns ens's joints

Writes ``<out>/<arch>.safetensors`` and ``<out>/<arch>.json`` (best weights) and checkpoints in
``<out>/checkpoints/<arch>/``, so several architectures can share one ``--out``. The progress bar
shows on a terminal unless ``--quiet``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("train", help="train a learned controller (seed 001/002 networks)")
    p.add_argument("--data", nargs="+", type=Path, default=[], help="episode folders or files")
    p.add_argument("--synthetic", action="store_true", help="train on tiny synthetic data (smoke test)")
    p.add_argument("--arch", default="seed002-III", help="architecture (default seed002-III); see --list")
    p.add_argument("--list", action="store_true", help="list architectures and exit")
    p.add_argument("--preset", default="quick", choices=["quick", "paper"], help="training preset")
    p.add_argument("--task", action="append", default=None, help="use only episodes of this task (repeatable)")
    p.add_argument("--val-fraction", type=float, default=0.4, help="trials per task held out (seed 002: 12/30)")
    p.add_argument("--epochs", type=int, help="override the preset")
    p.add_argument("--batch-size", type=int, help="override the preset")
    p.add_argument("--lr", type=float, help="override the preset's learning rate")
    p.add_argument("--optimiser", choices=["adam", "sgd"], help="override the preset's optimiser (adam; sgd:"
                   " with momentum 0.9, steps in proportion to each weight's gradient)")
    p.add_argument("--anchor", type=float, default=None, metavar="A",
                   help="with --init: L2-SP, a loss of A/2 times the squared distance of the weights from"
                        " the initial network's (default 0: none)")
    p.add_argument("--patience", type=int, help="early-stopping patience in epochs (0: off)")
    p.add_argument("--window", type=int, help="recurrent: steps per training window (0: whole trials)")
    p.add_argument("--start-windows", type=float, default=None, metavar="F",
                   help="recurrent: fraction of training windows cut from each trial's first step,"
                        " where the controller starts in use (default 0: windows start uniformly)")
    p.add_argument("--every", type=int, default=1, help="recurrent: keep every n-th step (1: 100 Hz)")
    p.add_argument("--max-steps", type=int, default=None,
                   help="train on the first steps of each trial only, e.g. 400 = the 4 s motion"
                        " without the hold after it (seed 002's trials are 400 steps)")
    p.add_argument("--cut-lost-grasps", action="store_true",
                   help="end each dropped DAgger rollout where its grasp was lost (both pads' taxels"
                        " still reading 0.1 N), not at the end of the recording")
    p.add_argument("--min-joint-distance", type=float, default=None, help="feed-forward: subsample near-duplicate steps")
    p.add_argument("--joint-target", default="measured",
                   choices=["measured", "commanded", "correction", "goal_correction"],
                   help="what the joint outputs learn: the next measured joints (the seeds), the "
                        "targets the demonstrator commanded (keeps the grasp's squeeze), or the "
                        "demonstrator's correction to posture interpolation at the same step (the "
                        "skill adds the designed motion back), or the correction of the goal it "
                        "implies (the skill interpolates towards the corrected goal)")
    p.add_argument("--repeat", action="append", default=[], metavar="FOLDER=K",
                   help="train on the episodes under FOLDER (one of --data) K times per epoch, e.g. a"
                        " new object's few demonstrations among many older episodes (validation keeps"
                        " them once)")
    p.add_argument("--distil", action="append", default=[], type=Path, metavar="FOLDER",
                   help="with --init: the episodes under FOLDER (one of --data) learn the initial"
                        " network's own joint predictions instead of their recorded labels (rehearsal"
                        " by distillation: it keeps doing what it did on them while the other folders"
                        " teach new corrections); repeatable")
    p.add_argument("--teacher", default=None, metavar="CONTROLLER",
                   help="with --distil: the controller whose joint predictions those episodes learn"
                        " (default: the --init network), e.g. an ensemble to compress into one network;"
                        " it must share the --init network's inputs, joint outputs and normalisation")
    p.add_argument("--model-arg", action="append", default=[], metavar="KEY=JSON",
                   help="network kwarg, e.g. dropout=0.1 or residual_joints=true")
    p.add_argument("--part-weight", action="append", default=[], metavar="PART=W",
                   help="loss weight of an output part, e.g. joints=10 (default 1 each)")
    p.add_argument("--device", default="auto", choices=["auto", "cpu", "cuda"])
    p.add_argument("--threads", type=int, default=None, help="torch CPU threads")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--dtype", default="float32", choices=["float32", "float16"], help="saved weights")
    p.add_argument("--out", type=Path, default=Path("out/train"), help="output folder")
    p.add_argument("--freeze", action="append", default=[], metavar="PREFIX",
                   help="keep the parameters whose names start with PREFIX (e.g. encoder., lstm.) as they"
                        " are and train the rest (repeatable; for fine-tunes with --init)")
    p.add_argument("--init", default=None, metavar="CONTROLLER",
                   help="fine-tune a saved controller (a stem, or pretrained:NAME for shipped weights):"
                        " its architecture, network arguments, joint target and normalisation are kept,"
                        " so its inputs mean what they meant (e.g. after adding expert-labelled rollouts,"
                        " handsdk rollouts)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=run)


def _model_args(pairs: list[str]) -> dict[str, Any]:
    """``KEY=VALUE`` pairs; values parsed as JSON where they parse, else kept as strings."""
    out: dict[str, Any] = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep:
            raise SystemExit(f"expected KEY=VALUE, got {pair!r}")
        try:
            out[key] = json.loads(value)
        except json.JSONDecodeError:
            out[key] = value
    return out


def _overrides(args: argparse.Namespace) -> dict[str, Any]:
    over: dict[str, Any] = {"seed": args.seed, "device": args.device}
    if args.epochs is not None:
        over["epochs"] = args.epochs
    if args.batch_size is not None:
        over["batch_size"] = args.batch_size
    if args.lr is not None:
        over["learning_rate"] = args.lr
    if args.patience is not None:
        over["patience"] = args.patience or None
    if args.window is not None:
        over["window"] = args.window or None
    if args.start_windows is not None:
        if not 0.0 <= args.start_windows <= 1.0:
            raise SystemExit(f"handsdk train: --start-windows takes a fraction in [0, 1], got {args.start_windows}")
        over["start_windows"] = args.start_windows
    if args.optimiser is not None:
        over["optimiser"] = args.optimiser
    if args.anchor is not None:
        if args.anchor < 0:
            raise SystemExit(f"handsdk train: --anchor takes a weight >= 0, got {args.anchor}")
        over["anchor"] = args.anchor
    if args.freeze:
        over["frozen"] = tuple(args.freeze)
    if args.part_weight:
        over["part_weights"] = {k: float(v) for k, v in _model_args(args.part_weight).items()}
    return over


def run(args: argparse.Namespace) -> int:
    import torch

    from handsdk.data.normalize import normalizer_from_dict
    from handsdk.models.card import save_controller
    from handsdk.models.registry import ARCHITECTURES, architecture, build
    from handsdk.training.config import TrainConfig, preset
    from handsdk.training.trainer import fit, seed_everything

    if args.list:
        width = max(map(len, ARCHITECTURES))
        for name, arch in ARCHITECTURES.items():
            print(f"{name:{width}s}  {arch.summary}")
        return 0
    if args.threads:
        torch.set_num_threads(args.threads)
    start = _initial(args)
    if args.anchor and start is None:
        raise SystemExit("handsdk train: --anchor pulls towards the --init network's weights; give --init")
    recurrent = architecture(args.arch).cls.is_recurrent
    if args.distil and (start is None or not recurrent):
        raise SystemExit("handsdk train: --distil needs --init with a recurrent network (the teacher is the"
                         " initial network, run over whole trials)")
    teacher = _teacher(args, start)
    train, val, data = _datasets(args, recurrent, None if start is None else normalizer_from_dict(
        start.card.normalisation.model_dump()), teacher=teacher)
    model_args = _model_args(args.model_arg)
    if model_args.get("pb_mode") == "trial":
        model_args.setdefault("n_pb", getattr(train, "n_episodes", len(train)))
    config = TrainConfig(**{**preset(args.preset, args.arch).model_dump(), **_overrides(args)})
    seed_everything(args.seed)
    model = build(args.arch, **model_args) if start is None else start.model.train()
    result = fit(
        model, train, val, config, architecture=args.arch, data=data,
        out_dir=args.out / "checkpoints" / args.arch, quiet=args.quiet,
    )
    weights, card_path = save_controller(args.out / args.arch, result.model, result.card, dtype=args.dtype)
    m = result.card.metrics
    print(
        f"{args.arch}: best val loss {m.val_loss:.5g} (train {m.train_loss:.5g}) at epoch {m.best_epoch} of"
        f" {m.epochs_run}, {m.optimiser_steps} steps, {m.wall_time_s:.0f} s on {m.device}\n"
        f"wrote {weights} and {card_path}"
    )
    return 0


def _initial(args: argparse.Namespace) -> Any:
    """The ``--init`` controller (a ``ControllerPolicy``), with ``args`` set from its card;
    None without ``--init``."""
    from handsdk.models.policy import ControllerPolicy

    if args.init is None:
        return None
    policy = ControllerPolicy.load(args.init)
    card = policy.card
    if card.ensemble:
        raise SystemExit(f"--init {args.init} is an ensemble of {len(card.ensemble)} networks: fine-tune each of"
                         " them and ensemble the results again (handsdk average --outputs)")
    args.arch = card.architecture
    args.joint_target = card.inputs.joint_output
    if args.model_arg:
        raise SystemExit("--model-arg does not apply with --init: the network keeps its card's arguments")
    print(f"fine-tuning {args.init} ({card.architecture}, {card.inputs.joint_output} joints, its normalisation)",
          file=sys.stderr)
    return policy


def _teacher(args: argparse.Namespace, start: Any) -> Any:
    """The network ``--distil`` episodes learn from: ``--teacher``, else the ``--init`` network."""
    from handsdk.models.policy import ControllerPolicy

    if args.teacher is None:
        return None if start is None else start.model
    if not args.distil:
        raise SystemExit("handsdk train: --teacher labels the --distil episodes: name them with --distil")
    teacher = ControllerPolicy.load(args.teacher)
    # its predictions become targets in the student's units: they must mean the same thing
    differ = [field for field in ("architecture", "inputs", "normalisation")
              if getattr(teacher.card, field) != getattr(start.card, field)]
    if differ:
        raise SystemExit(f"handsdk train: --teacher {args.teacher} and --init {args.init} differ in their"
                         f" {', '.join(differ)}: a teacher's predictions are targets only for a network that"
                         " reads and writes what it does")
    print(f"distilling {args.teacher} into the episodes under {', '.join(map(str, args.distil))}", file=sys.stderr)
    return teacher.model


def _datasets(args: argparse.Namespace, recurrent: bool, normalizer: Any = None,
              teacher: Any = None) -> tuple[Any, Any, Any]:
    """(train, validation, data summary); with ``--distil``, the trials under its folders take
    ``teacher``'s joint predictions as targets (in both splits)."""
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

    if args.synthetic:
        kind = SyntheticTrials if recurrent else SyntheticSteps
        synthetic = kind(12, 60, seed=args.seed), kind(6, 60, seed=args.seed + 1)
        return *synthetic, summarise(*synthetic).model_copy(update={"source": "synthetic"})
    if not args.data:
        print("handsdk train: give --data FOLDER... (episodes from `handsdk collect`) or --synthetic", file=sys.stderr)
        raise SystemExit(2)
    paths = find_episodes(args.data, args.task)
    train_paths, val_paths = split_episodes(paths, args.val_fraction, args.seed)
    objects, tasks = episode_objects(train_paths), episode_tasks(train_paths)  # each episode once
    repeats = _repeats(args.repeat, args.data)
    train_paths = repeat_episodes(train_paths, repeats)
    train, val = episode_datasets(
        train_paths, val_paths, recurrent=recurrent, every=args.every, min_joint_distance=args.min_joint_distance,
        joint_target=args.joint_target, max_steps=args.max_steps, normalizer=normalizer,
        cut_lost_grasps=args.cut_lost_grasps,
    )
    distil = [_among_data("--distil", folder, args.data) for folder in args.distil]
    if distil:
        def distilled(split: Any, paths: list[Path]) -> Any:  # a trial is its episode's position in paths
            trials = {i for i, path in enumerate(paths) if is_under(path, distil)}
            return TeacherJoints(split, teacher, trials, quiet=args.quiet)
        train, val = distilled(train, train_paths), (None if val is None else distilled(val, val_paths))
    data = summarise(train, val).model_copy(
        update={"source": " ".join(str(d) for d in args.data)
                + "".join(f" (repeat {root} x{times})" for root, times in repeats.items()),
                "objects": objects,
                "tasks": tasks,
                "notes": f"joint outputs: {args.joint_target} joints"
                         + (f"; fine-tuned from {args.init}" if args.init else "")
                         + (f"; joint targets under {', '.join(map(str, distil))} from"
                            f" {'the initial network' if args.teacher is None else args.teacher} (distilled)"
                            if distil else "")
                         + ("; dropped rollouts cut where their grasp was lost" if args.cut_lost_grasps else "")}
    )
    return train, val, data


def _repeats(pairs: list[str], data: list[Path]) -> dict[Path, int]:
    """``--repeat FOLDER=K`` pairs; each FOLDER must be one of (or inside one of) ``--data``."""
    out: dict[Path, int] = {}
    for pair in pairs:
        folder, sep, times = pair.rpartition("=")
        if not sep or not times.isdigit() or int(times) < 1:
            raise SystemExit(f"handsdk train: --repeat takes FOLDER=K with K >= 1, got {pair!r}")
        out[_among_data("--repeat", Path(folder), data)] = int(times)
    return out


def _among_data(flag: str, folder: Path, data: list[Path]) -> Path:
    """``folder``, checked to be one of (or inside one of) ``--data``."""
    from handsdk.training.episodes import is_under

    if not is_under(folder, data):
        raise SystemExit(f"handsdk train: {flag} {folder}: not among --data")
    return folder
