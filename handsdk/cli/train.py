"""``handsdk train``: train a controller from recorded episodes and write weights + card
(:func:`handsdk.training.run.train`, which Python code calls with the same options).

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
from pathlib import Path
from typing import TYPE_CHECKING, Any

from handsdk.cli._options import thread_count
from handsdk.interfaces.errors import ConfigurationError

if TYPE_CHECKING:
    from handsdk.training.run import TrainRun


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
    p.add_argument("--repeat", action="append", default=[], metavar="FOLDER=K", type=_repeat,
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
    p.add_argument("--threads", type=thread_count, default=None, help="torch CPU threads (default: torch's)")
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
            raise ConfigurationError(f"expected KEY=VALUE, got {pair!r}")
        try:
            out[key] = json.loads(value)
        except json.JSONDecodeError:
            out[key] = value
    return out


def _repeat(text: str) -> tuple[Path, int]:
    """``--repeat FOLDER=K``."""
    folder, sep, times = text.rpartition("=")
    if not sep or not times.isdigit() or int(times) < 1:
        raise argparse.ArgumentTypeError(f"takes FOLDER=K with K >= 1, got {text!r}")
    return Path(folder), int(times)


def _training(args: argparse.Namespace) -> dict[str, Any]:
    """The TrainConfig settings the options give (the rest: the preset's)."""
    over: dict[str, Any] = {"device": args.device}
    for field, value in (("epochs", args.epochs), ("batch_size", args.batch_size), ("learning_rate", args.lr),
                         ("optimiser", args.optimiser), ("anchor", args.anchor),
                         ("start_windows", args.start_windows)):
        if value is not None:
            over[field] = value
    if args.patience is not None:
        over["patience"] = args.patience or None  # 0: off
    if args.window is not None:
        over["window"] = args.window or None  # 0: whole trials
    if args.freeze:
        over["frozen"] = tuple(args.freeze)
    if args.part_weight:
        over["part_weights"] = {k: float(v) for k, v in _model_args(args.part_weight).items()}
    return over


def train_run(args: argparse.Namespace) -> TrainRun:
    """The :class:`~handsdk.training.run.TrainRun` the options describe."""
    from handsdk.training.run import TrainRun

    return TrainRun(
        data=tuple(args.data), synthetic=args.synthetic, arch=args.arch, preset=args.preset,
        training=_training(args), tasks=tuple(args.task) if args.task else None, val_fraction=args.val_fraction,
        every=args.every, max_steps=args.max_steps, cut_lost_grasps=args.cut_lost_grasps,
        min_joint_distance=args.min_joint_distance, joint_target=args.joint_target, repeat=dict(args.repeat),
        distil=tuple(args.distil), teacher=args.teacher, model_args=_model_args(args.model_arg), init=args.init,
        seed=args.seed, dtype=args.dtype, out=args.out, quiet=args.quiet,
    )


def run(args: argparse.Namespace) -> int:
    from handsdk.training.run import train

    if args.list:
        from handsdk.models.registry import ARCHITECTURES

        width = max(map(len, ARCHITECTURES))
        for name, arch in ARCHITECTURES.items():
            print(f"{name:{width}s}  {arch.summary}")
        return 0
    if args.threads:
        import torch

        torch.set_num_threads(args.threads)
    trained = train(train_run(args))
    m = trained.metrics
    print(
        f"{trained.arch}: best val loss {m.val_loss:.5g} (train {m.train_loss:.5g}) at epoch {m.best_epoch} of"
        f" {m.epochs_run}, {m.optimiser_steps} steps, {m.wall_time_s:.0f} s on {m.device}\n"
        f"wrote {trained.weights} and {trained.card}"
    )
    return 0
