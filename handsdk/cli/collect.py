"""``handsdk collect``: record demonstrations in simulation (the adaptive demonstrator, the contact
servo, plain interpolation control or a learned controller; random initial positions placed by
the stage, successful trials kept), through :func:`handsdk.demonstrations.run.collect`.

    handsdk collect --out demos --tasks twist push --trials 30
    handsdk collect --out cyl --object cylinder_40 --offset-mm 7.5
    handsdk collect --out own --demonstrator learned --controller pretrained:twist_push
"""

from __future__ import annotations

import argparse
from pathlib import Path

from handsdk.cli._options import add_controller_argument, add_object_argument, add_trial_options


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("collect", help="record demonstrations in simulation (successful trials)",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, required=True, help="folder for the episodes (one sub-folder per task)")
    p.add_argument("--tasks", nargs="+", default=["twist", "push"],
                   help="twist, push, translate or numbers in [-1, 1]")
    p.add_argument("--trials", type=int, default=30, help="successful trials per task (seeds: 30)")
    add_object_argument(p)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--demonstrator", default="adaptive", choices=["adaptive", "servo", "interpolation", "learned"],
                   help="adaptive: interpolation whose goal adapts to the true object position (retries);"
                        " servo: interpolation corrected every step on the true contacts;"
                        " interpolation: the seeds' plain posture interpolation;"
                        " learned: the --controller network's own successes (rehearsal for a fine-tune)")
    add_controller_argument(p, role="the learned demonstrator's network (pretrained:NAME or a stem)",
                            aliases=("--learner",))
    p.add_argument("--keep-failures", action="store_true", help="also keep unsuccessful trials")
    add_trial_options(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from handsdk.cli._options import apply_threads, trial_fields, validated
    from handsdk.demonstrations.run import CollectRun, collect

    apply_threads(args)
    config = validated(CollectRun, out=args.out, **trial_fields(args), trials=args.trials,
                       demonstrator=args.demonstrator, controller=args.controller, keep_failures=args.keep_failures)
    for report in collect(config):
        print(f"{report.task}: kept {report.kept} successful trials of {report.attempts} offsets "
              f"({report.success_rate:.0%}; {report.tries} trials run) in {report.folder}")
    return 0
