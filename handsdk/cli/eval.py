"""``handsdk eval``: the papers' evaluation protocols in simulation, interpolation control alongside
(:func:`handsdk.evaluation.run.evaluate`).

Examples::

    handsdk eval --controller interpolation --trials 10                     # the baseline alone
    handsdk eval --controller out/train --tasks twist push --grid-mm --sweep   # every net in a folder
    handsdk eval --controller pretrained --object sphere_40 sphere_50 egg_40 --out out/eval

Each ``--controller`` is a name of the controller vocabulary every command takes
(:mod:`handsdk.controllers`): ``interpolation``, ``pretrained`` (every shipped network: twist/push,
translate), ``pretrained:NAME`` (one of them, e.g. ``pretrained:twist_push``), ``pretrained-map``
(the shipped correction map), a saved controller (``out/train/seed002-III`` or its
``.safetensors``; or a correction map from ``handsdk ceiling --save``) or a folder of them.
Interpolation control is added for comparison unless ``--no-baseline``; ``--baseline-from RUN``
takes its episodes from an earlier run's ``--out`` instead (same offsets and postures). Writes ``report.md``,
``results.json``, ``outcomes.jsonl`` and one ``grid_*.png`` per grid under ``--out``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from handsdk.cli._options import (
    add_controller_argument,
    add_object_argument,
    add_trial_options,
    add_view_arguments,
    newtons_or_off,
)
from handsdk.skills.grip_reflex import GRIP_FLOOR


def register(sub: argparse._SubParsersAction[Any]) -> None:
    p = sub.add_parser("eval", help="evaluate controllers with the seeds' protocols in simulation",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_controller_argument(p, repeatable=True, role="a controller to evaluate (default: pretrained)")
    p.add_argument("--keep-squeeze", nargs="?", const="on", default="off", choices=["off", "on", "both"],
                   help="learned skills add the start grasp's PD offset to their predictions (not in the"
                        " seeds); 'both' evaluates each learned controller with and without")
    p.add_argument("--soft-start-s", "--soft-start", type=float, default=None, metavar="S", dest="soft_start",
                   help="learned skills fade their targets in from posture interpolation's over S s"
                        " (default: 0.3 for networks trained on correction targets, else 0)")
    p.add_argument("--grip-reflex-n", "--grip-reflex", type=newtons_or_off, default=GRIP_FLOOR, metavar="N",
                   dest="grip_reflex",
                   help="learned skills whose network reads the taxels squeeze on (index j1, thumb j2)"
                        " while either pad's taxels read less than N newtons of normal force in all"
                        f" (not in the seeds; default {GRIP_FLOOR:g}; 0: off)")
    p.add_argument("--no-baseline", action="store_true", help="do not add interpolation control")
    p.add_argument("--baseline-from", type=Path, default=None, metavar="RUN",
                   help="take interpolation control's episodes from an earlier handsdk eval --out RUN (same"
                        " objects, tasks, offsets and postures) instead of running them again")
    p.add_argument("--tasks", nargs="+", default=["twist", "push"],
                   help="twist, push, translate (on its own postures) or numbers in [-1, 1]")
    add_object_argument(p, repeatable=True, aliases=("--objects",))
    p.add_argument("--trials", type=int, default=10, help="success trials per controller, task and object")
    p.add_argument("--grid-mm", "--grid", type=float, nargs="?", const=7.5, default=None, metavar="HALF_WIDTH_MM",
                   dest="grid", help="run the 2.5 mm grid of seed 002 Fig. 6 over +-HALF_WIDTH_MM (default 7.5:"
                                     " 7x7; on the first object)")
    p.add_argument("--grid-repeats", type=int, default=3, help="trials per grid position")
    p.add_argument("--sweep", action="store_true", help="task-parameter sweep -1, -0.5, 0, 0.5, 1")
    p.add_argument("--sweep-trials", type=int, default=10)
    p.add_argument("--seed", type=int, default=0, help="offsets and simulation seeds")
    p.add_argument("--judge", choices=["full", "contacts"], default="full",
                   help="success: 'full' = held, contacts where the task leaves them and the fingertips arranged"
                        " as in the centred reference grasp (pinch axis, pad opposition, no joint on a limit);"
                        " 'contacts' = held and the contacts alone. The report shows both")
    p.add_argument("--postures-cache", type=Path, default=None,
                   help="folder of designed postures (default $XDG_CACHE_HOME/handsdk/postures)")
    add_trial_options(p)
    p.add_argument("--out", type=Path, default=Path("out/eval"), help="output folder")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_view_arguments(p)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from handsdk.cli._options import (
        apply_threads,
        live_view,
        objects_of,
        offset_square,
        sweep_options,
        task_or_number,
        validated,
    )
    from handsdk.evaluation.protocols import SWEEP, EvalConfig
    from handsdk.evaluation.run import EvaluationRun, default_postures_cache, evaluate

    apply_threads(args)
    half_width, centre = offset_square(args)
    protocol = validated(
        EvalConfig, tasks=tuple(map(task_or_number, args.tasks)), objects=tuple(o.name for o in objects_of(args)),
        trials=args.trials, half_width=half_width, centre=centre,
        grid_half_width=None if args.grid is None else args.grid / 1000, grid_repeats=args.grid_repeats,
        sweep=SWEEP if args.sweep else (), sweep_trials=args.sweep_trials, seed=args.seed,
        encoder_error=args.encoder_error, judge=args.judge)
    config = validated(
        EvaluationRun, controllers=tuple(args.controller or ["pretrained"]), baseline=not args.no_baseline,
        baseline_from=args.baseline_from, keep_squeeze=args.keep_squeeze, soft_start=args.soft_start,
        grip_floor=args.grip_reflex, protocol=protocol, postures=tuple(args.postures), grasp_force=args.grasp_force,
        postures_cache=args.postures_cache or default_postures_cache(), out=args.out, quiet=args.quiet,
        sweep=sweep_options(args, args.out))
    with live_view(args) as view:
        evaluation = evaluate(config, watch=view.watch if view.active else None)
    if evaluation.unused_postures:
        print(f"handsdk eval: warning: --postures named {', '.join(evaluation.unused_postures)}, which no trial"
              " ran on", file=sys.stderr)
    print(evaluation.written[0].read_text())
    print(f"wrote {len(evaluation.written)} files under {args.out}", file=sys.stderr)
    return 0
