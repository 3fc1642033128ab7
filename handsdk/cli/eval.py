"""``handsdk eval``: the papers' evaluation protocols in simulation, interpolation control alongside.

Examples::

    handsdk eval --controller interpolation --trials 10                     # the baseline alone
    handsdk eval --controller out/train --tasks twist push --grid --sweep   # every net in a folder
    handsdk eval --controller pretrained --objects sphere_40 sphere_50 egg_40 --out out/eval

Each ``--controller`` is ``interpolation``, ``pretrained`` (every shipped network: twist/push,
translate), ``pretrained:NAME`` (one of them, e.g. ``pretrained:twist_push``), ``pretrained-map``
(the shipped correction map), a saved controller (``out/train/seed002-III`` or its
``.safetensors``; or a correction map from ``handsdk ceiling --save``) or a folder of them.
Interpolation control is added for comparison unless ``--no-baseline``; ``--baseline-from RUN``
takes its episodes from an earlier run's ``--out`` instead (same offsets and postures). Writes ``report.md``,
``results.json``, ``outcomes.jsonl`` and one ``grid_*.png`` per grid under ``--out``.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
from pathlib import Path
from typing import Any

from handsdk.cli._offsets import add_centre_argument, centre
from handsdk.cli._postures import add_postures_argument, newtons_or_off
from handsdk.cli._threads import add_threads_argument, apply_threads
from handsdk.cli._world import add_encoder_error_argument
from handsdk.skills.grip_reflex import GRIP_FLOOR


def _default_cache() -> Path:
    root = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(root) / "handsdk" / "postures"


def register(sub: argparse._SubParsersAction[Any]) -> None:
    p = sub.add_parser("eval", help="evaluate controllers with the seeds' protocols in simulation")
    p.add_argument("--controller", action="append", default=None, metavar="SPEC",
                   help="interpolation | pretrained | pretrained:NAME | pretrained-map | controller"
                        " file/stem (a network, or a correction map from handsdk ceiling --save) |"
                        " folder (repeatable; default: pretrained)")
    p.add_argument("--keep-squeeze", nargs="?", const="on", default="off", choices=["off", "on", "both"],
                   help="learned skills add the start grasp's PD offset to their predictions (not in the"
                        " seeds); 'both' evaluates each learned controller with and without")
    p.add_argument("--soft-start", type=float, default=None, metavar="S",
                   help="learned skills fade their targets in from posture interpolation's over S s"
                        " (default: 0.3 for networks trained on correction targets, else 0)")
    p.add_argument("--grip-reflex", type=newtons_or_off, default=GRIP_FLOOR, metavar="N",
                   help="learned skills whose network reads the taxels squeeze on (index j1, thumb j2)"
                        " while either pad's taxels read less than N newtons of normal force in all"
                        f" (not in the seeds; default {GRIP_FLOOR:g}; 0: off)")
    p.add_argument("--no-baseline", action="store_true", help="do not add interpolation control")
    p.add_argument("--baseline-from", type=Path, default=None, metavar="RUN",
                   help="take interpolation control's episodes from an earlier handsdk eval --out RUN (same"
                        " objects, tasks, offsets and postures) instead of running them again")
    p.add_argument("--tasks", nargs="+", default=["twist", "push"],
                   help="twist, push, translate (on its own postures) or numbers in [-1, 1]")
    p.add_argument("--objects", nargs="+", default=["sphere_40"],
                   help="<shape>_<mm> (sphere, cylinder, egg, cube; 20-60 mm); the first is the grid's"
                        " and the sweep's")
    p.add_argument("--trials", type=int, default=10, help="success trials per controller, task and object")
    p.add_argument("--half-width", type=float, default=5.0, help="mm, random offsets in +-this (x and y)")
    add_centre_argument(p, "--half-width")
    p.add_argument("--grid", type=float, nargs="?", const=7.5, default=None, metavar="HALF_WIDTH_MM",
                   help="run the 2.5 mm grid of seed 002 Fig. 6 over +-HALF_WIDTH_MM (default 7.5: 7x7)")
    p.add_argument("--grid-repeats", type=int, default=3, help="trials per grid position")
    p.add_argument("--sweep", action="store_true", help="task-parameter sweep -1, -0.5, 0, 0.5, 1")
    p.add_argument("--sweep-trials", type=int, default=10)
    p.add_argument("--seed", type=int, default=0, help="offsets and simulation seeds")
    add_encoder_error_argument(p)
    p.add_argument("--postures-cache", type=Path, default=None,
                   help=f"designed postures (default {_default_cache()})")
    add_postures_argument(p)
    add_threads_argument(p)
    p.add_argument("--out", type=Path, default=Path("out/eval"), help="output folder")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from handsdk.evaluation.baseline import load_baseline
    from handsdk.evaluation.protocols import (
        SWEEP,
        EvalConfig,
        PostureCache,
        SkillOptions,
        evaluate,
        resolve_controllers,
    )
    from handsdk.evaluation.report import write_report
    from handsdk.interfaces.errors import ConfigurationError

    apply_threads(args)
    specs = list(args.controller or ["pretrained"])
    if args.baseline_from is not None and (args.no_baseline or "interpolation" in specs):
        print("handsdk eval: --baseline-from reuses interpolation control's episodes: leave out --no-baseline"
              " and --controller interpolation", file=sys.stderr)
        return 2
    if not args.no_baseline and args.baseline_from is None and "interpolation" not in specs:
        specs.insert(0, "interpolation")
    try:
        baseline = None if args.baseline_from is None else load_baseline(args.baseline_from)
        options = SkillOptions(keep_squeeze=args.keep_squeeze == "on", soft_start=args.soft_start,
                               grip_floor=args.grip_reflex)
        controllers = resolve_controllers(specs, options)
        if args.keep_squeeze == "both":
            learned = [s for s in specs if s != "interpolation"]
            controllers += resolve_controllers(learned, dataclasses.replace(options, keep_squeeze=True))
        config = EvalConfig.model_validate({
            "tasks": tuple(_number_or_name(t) for t in args.tasks),
            "objects": tuple(args.objects), "trials": args.trials, "half_width": args.half_width / 1000,
            "centre": centre(args),
            "grid_half_width": None if args.grid is None else args.grid / 1000, "grid_repeats": args.grid_repeats,
            "sweep": SWEEP if args.sweep else (), "sweep_trials": args.sweep_trials, "seed": args.seed,
            "encoder_error": args.encoder_error,
        })
        postures = PostureCache(args.postures_cache or _default_cache(), files=args.postures,
                                grasp_force=args.grasp_force)
    except (ConfigurationError, ValueError) as err:
        print(f"handsdk eval: {err}", file=sys.stderr)
        return 2
    reusing = "" if baseline is None else f" (interpolation from {args.baseline_from})"
    print(f"handsdk eval: {', '.join(c.label for c in controllers)} on {', '.join(config.objects)}{reusing}",
          file=sys.stderr)
    try:
        results = evaluate(controllers, config, postures=postures, baseline=baseline, quiet=args.quiet)
    except ConfigurationError as err:
        print(f"handsdk eval: {err}", file=sys.stderr)
        return 2
    if postures.unused:
        print(f"handsdk eval: warning: --postures named {', '.join(postures.unused)}, which no trial ran on",
              file=sys.stderr)
    written = write_report(results, args.out)
    print(written[0].read_text())
    print(f"wrote {len(written)} files under {args.out}", file=sys.stderr)
    return 0


def _number_or_name(text: str) -> str | float:
    try:
        return float(text)
    except ValueError:
        return text
