"""``handsdk rollouts``: record a learned controller's own trials, labelled by an expert (DAgger,
:mod:`handsdk.demonstrations.dagger`), to fine-tune it on the states its errors lead to.

    handsdk rollouts --learner pretrained:twist_push --out rollouts --tasks twist push --trials 150
    handsdk rollouts --learner pretrained:twist_push --out corner --tasks push --offset-mm 2 --centre-mm -3 -3
    handsdk train --data demos rollouts --init pretrained:twist_push --max-steps 400 --part-weight joints=20

The expert is a correction map (``handsdk ceiling --save STEM``; default the shipped one) read at
each trial's true offset. Every grasped trial is kept, successful or not.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from handsdk.cli._offsets import add_offset_arguments, offset_square
from handsdk.cli._postures import add_postures_argument
from handsdk.cli._threads import add_threads_argument, apply_threads
from handsdk.cli._world import add_encoder_error_argument


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("rollouts", help="record a learned controller's trials labelled by an expert (DAgger)")
    p.add_argument("--learner", required=True, metavar="CONTROLLER",
                   help="a saved controller's stem, or pretrained:NAME for shipped weights")
    p.add_argument("--expert", default="pretrained-map", metavar="MAP",
                   help="a correction map's stem (handsdk ceiling --save), or pretrained-map")
    p.add_argument("--out", type=Path, required=True, help="folder for the episodes (one sub-folder per task)")
    p.add_argument("--tasks", nargs="+", default=["twist", "push"],
                   help="twist, push, translate (on its own postures) or numbers in [-1, 1]")
    p.add_argument("--object", default="sphere_40", help="<shape>_<mm>, as in handsdk eval")
    add_postures_argument(p, grasp_force=None)  # training data: the start as solved, as before
    p.add_argument("--trials", type=int, default=100, help="grasped rollouts per task")
    add_offset_arguments(p)
    p.add_argument("--mix", type=float, default=0.0,
                   help="weight of the expert's target in the commanded one (0: the learner alone)")
    p.add_argument("--seed", type=int, default=0, help="of the offsets (keep it apart from eval's seeds)")
    add_encoder_error_argument(p)
    add_threads_argument(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from handsdk.data.features import keep_postures
    from handsdk.demonstrations.collect import write_reports
    from handsdk.demonstrations.dagger import collect_rollouts
    from handsdk.evaluation.protocols import ObjectSpec, PostureCache
    from handsdk.interfaces.errors import ConfigurationError
    from handsdk.models.policy import ControllerPolicy
    from handsdk.skills.base import task_parameter
    from handsdk.skills.correction_map import load_correction_maps, shipped_map

    apply_threads(args)
    try:
        obj = ObjectSpec.parse(args.object)
        learner = ControllerPolicy.load(args.learner)
        maps, _, _ = load_correction_maps(shipped_map() if args.expert == "pretrained-map" else args.expert)
        missing = [t for t in args.tasks if task_parameter(t) not in maps]
        if missing:
            raise ConfigurationError(f"the expert {args.expert} has no map for {missing} (it has task"
                                     f" parameters {sorted(maps)})")
        cache = PostureCache(files=args.postures, grasp_force=args.grasp_force)
        postures = {task: cache.get(obj, task) for task in args.tasks}
        for task, p in postures.items():  # before anything is written: a cube has no twist goal
            p.check_task(task)
    except (ConfigurationError, ValueError, RuntimeError) as err:  # RuntimeError: no postures hold it
        print(f"handsdk rollouts: {err}", file=sys.stderr)
        return 2
    for kept in {p.name: p for p in postures.values()}.values():  # training needs the designed motion
        keep_postures(args.out, kept)
    reports = []
    half_width, centre = offset_square(args)
    for k, task in enumerate(args.tasks):
        report = collect_rollouts(args.out / str(task), postures[task], task, obj.config(), learner,
                                  maps[task_parameter(task)], trials=args.trials, seed=args.seed + 1000 * k,
                                  mix=args.mix, progress=False if args.quiet else None,
                                  half_width=half_width, centre=centre, encoder_error=args.encoder_error)
        reports.append(report)
        print(f"{task}: recorded {report.kept} grasped rollouts ({report.successes} successful, mix"
              f" {report.mix:g}) in {report.folder}")
    write_reports(args.out / "rollouts.json",
                  [{**r.__dict__, "learner": args.learner, "expert": args.expert} for r in reports])
    return 0
