"""``handsdk demo``: the twist in MuJoCo from centred and off-centre grasps, by interpolation
control and by the shipped learned controller."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from handsdk.cli._options import add_controller_argument, add_view_arguments, live_view


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("demo", help="run the twist in simulation, interpolation and learned; table + filmstrip")
    p.add_argument("--out", type=Path, default=Path("out/demo"), help="output folder")
    p.add_argument("--task", default="twist", choices=["twist", "push", "translate"])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--no-learned", action="store_true", help="interpolation control only")
    add_controller_argument(p, repeatable=True, role="a controller to run instead of the default ones"
                            " (interpolation, the shipped network, the shipped correction map)")
    p.add_argument("--hand", default="allegro", choices=["allegro", "twendy-one"],
                   help="twendy-one: seed 000's regrasp by interpolation, with the skin drawn")
    add_view_arguments(p)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")  # headless by default
    with live_view(args) as view:
        watch = view.watch if view.active else None
        if args.hand == "twendy-one":
            from handsdk.demo_twendy import run_twendy_demo

            run_twendy_demo(args.out, seed=args.seed, watch=watch)
            return 0
        from handsdk.demo import run_demo

        run_demo(args.out, task=args.task, seed=args.seed, learned=not args.no_learned,
                 controllers=tuple(args.controller or ()), watch=watch)
    return 0
