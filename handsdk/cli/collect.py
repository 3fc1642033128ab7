"""``handsdk collect``: record demonstrations in simulation (the adaptive demonstrator, the contact
servo, plain interpolation control or a learned controller; random initial positions placed by
the stage, successful trials kept)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from handsdk.cli._offsets import add_offset_arguments, offset_square
from handsdk.cli._postures import add_grasp_force_argument
from handsdk.cli._threads import add_threads_argument, apply_threads
from handsdk.cli._world import add_encoder_error_argument

if TYPE_CHECKING:
    from handsdk.models.policy import ControllerPolicy
    from handsdk.sim.config import ObjectConfig
    from handsdk.skills.postures import Postures


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("collect", help="record demonstrations in simulation (successful trials)")
    p.add_argument("--out", type=Path, required=True, help="folder for the episodes (one sub-folder per task)")
    p.add_argument("--tasks", nargs="+", default=["twist", "push"],
                   help="twist, push, translate or numbers in [-1, 1]")
    p.add_argument("--trials", type=int, default=30, help="successful trials per task (seeds: 30)")
    add_offset_arguments(p)
    p.add_argument("--shape", default="sphere", choices=["sphere", "cylinder", "egg", "cube"])
    p.add_argument("--size", type=float, default=0.040, help="object size, m")
    p.add_argument("--postures", default=None, help="postures file (default: shipped for the object, or designed)")
    add_grasp_force_argument(p, grasp_force=None)  # the start as solved, as the shipped network's data
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--demonstrator", default="adaptive", choices=["adaptive", "servo", "interpolation", "learned"],
                   help="adaptive: interpolation whose goal adapts to the true object position (retries);"
                        " servo: interpolation corrected every step on the true contacts;"
                        " interpolation: the seeds' plain posture interpolation;"
                        " learned: the --learner controller's own successes (rehearsal for a fine-tune)")
    p.add_argument("--learner", metavar="CONTROLLER", default=None,
                   help="the learned demonstrator's controller: a saved stem, or pretrained:NAME")
    p.add_argument("--keep-failures", action="store_true", help="also keep unsuccessful trials")
    add_encoder_error_argument(p)
    add_threads_argument(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from handsdk.data.features import keep_postures
    from handsdk.demonstrations.collect import collect, write_reports
    from handsdk.sim.config import ObjectConfig

    apply_threads(args)
    obj = ObjectConfig(shape=args.shape, size=args.size)
    learner = _learner(args)
    reports = []
    designed: dict[str, Postures] = {}  # twist and push share theirs
    half_width, centre = offset_square(args)
    try:  # every task's postures before any episode is written
        postures_of = {task: _postures(args, obj, task, designed) for task in args.tasks}
    except RuntimeError as err:  # no task's centred reference trial holds the object
        print(f"handsdk collect: {err}", file=sys.stderr)
        return 2
    for kept in designed.values():
        keep_postures(args.out, kept)
    for k, task in enumerate(args.tasks):
        postures = postures_of[task]
        report = collect(args.out / str(task), postures, task, obj, trials=args.trials,
                         seed=args.seed + 1000 * k, half_width=half_width, centre=centre,
                         keep_failures=args.keep_failures, progress=False if args.quiet else None,
                         demonstrator=args.demonstrator, learner=learner, encoder_error=args.encoder_error)
        reports.append(report)
        print(f"{task}: kept {report.kept} successful trials of {report.attempts} offsets "
              f"({report.success_rate:.0%}; {report.tries} trials run) in {report.folder}")
    write_reports(args.out / "collection.json", [r.__dict__ for r in reports])
    return 0


def _learner(args: argparse.Namespace) -> ControllerPolicy | None:
    """The ``--learner`` policy for ``--demonstrator learned`` (exit 2 on a mismatch or a bad name)."""
    from handsdk.demonstrations.collect import check_learner
    from handsdk.interfaces import ConfigurationError
    from handsdk.models.policy import ControllerPolicy

    try:
        check_learner(args.demonstrator, args.learner)
        return None if args.learner is None else ControllerPolicy.load(args.learner)
    except (ValueError, ConfigurationError, OSError) as err:
        print(f"handsdk collect: {err}", file=sys.stderr)
        raise SystemExit(2) from err


def _postures(args: argparse.Namespace, obj: ObjectConfig, task: str,
              designed: dict[str, Postures]) -> Postures:
    """``--postures``, else the shipped postures ``task`` runs on for the object, else designed
    (into ``designed``, which the caller saves with the episodes: training on correction targets
    needs the designed motion).

    Raises:
        ConfigurationError: postures with no goal for ``task``.
        RuntimeError: no postures could be designed (no task's reference trial holds the object).
    """
    from handsdk.interfaces import ConfigurationError
    from handsdk.skills.postures import load_postures, postures_name
    from handsdk.skills.postures.design import design

    name = args.postures or postures_name(f"{obj.shape}_{round(obj.size * 1000)}", task)
    if name in designed:
        postures = designed[name]
    else:
        try:
            postures = load_postures(name)
        except ConfigurationError:
            print(f"no shipped postures {name!r}; designing them for {obj.shape} {obj.size * 1000:.0f} mm",
                  file=sys.stderr)
            postures = designed[name] = design(obj, translate=task == "translate")
    postures.check_task(task)  # a cube has a push goal and no twist goal
    return postures.pressing_to(args.grasp_force)
