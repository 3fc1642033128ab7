"""``handsdk rollouts``: record a learned controller's own trials, labelled by an expert (DAgger,
:mod:`handsdk.demonstrations.dagger`), to fine-tune it on the states its errors lead to, through
:func:`handsdk.demonstrations.run.rollouts`.

    handsdk rollouts --controller pretrained:twist_push --out rollouts --tasks twist push --trials 150
    handsdk rollouts --controller pretrained:twist_push --out corner --tasks push --offset-mm 2 --centre-mm -3 -3
    handsdk train --data demos rollouts --init pretrained:twist_push --max-steps 400 --part-weight joints=20

The expert is a correction map (``handsdk ceiling --save STEM``; default the shipped one) read at
each trial's true offset. Every grasped trial is kept, successful or not.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from handsdk.cli._options import add_controller_argument, add_object_argument, add_trial_options


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("rollouts", help="record a learned controller's trials labelled by an expert (DAgger)",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_controller_argument(p, required=True, role="the learner (pretrained:NAME or a saved network's stem)",
                            aliases=("--learner",))
    p.add_argument("--expert", default="pretrained-map", metavar="MAP",
                   help="a correction map's stem (handsdk ceiling --save), or pretrained-map")
    p.add_argument("--out", type=Path, required=True, help="folder for the episodes (one sub-folder per task)")
    p.add_argument("--tasks", nargs="+", default=["twist", "push"],
                   help="twist, push, translate (on its own postures) or numbers in [-1, 1]")
    add_object_argument(p)
    p.add_argument("--trials", type=int, default=100, help="grasped rollouts per task")
    p.add_argument("--mix", type=float, default=0.0,
                   help="weight of the expert's target in the commanded one (0: the learner alone)")
    p.add_argument("--seed", type=int, default=0, help="of the offsets (keep it apart from eval's seeds)")
    add_trial_options(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from handsdk.cli._options import apply_threads, trial_fields, validated
    from handsdk.demonstrations.run import RolloutsRun, rollouts

    apply_threads(args)
    config = validated(RolloutsRun, out=args.out, **trial_fields(args), controller=args.controller,
                       expert=args.expert, trials=args.trials, mix=args.mix)
    for report in rollouts(config):
        print(f"{report.task}: recorded {report.kept} grasped rollouts ({report.successes} successful, mix"
              f" {report.mix:g}) in {report.folder}")
    return 0
