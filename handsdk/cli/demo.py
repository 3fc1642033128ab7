"""``handsdk demo``: the twist in MuJoCo from centred and off-centre grasps, by interpolation
control and by the shipped learned controller."""

from __future__ import annotations

import argparse
import os
from pathlib import Path


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("demo", help="run the twist in simulation, interpolation and learned; table + filmstrip")
    p.add_argument("--out", type=Path, default=Path("out/demo"), help="output folder")
    p.add_argument("--task", default="twist", choices=["twist", "push", "translate"])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--no-learned", action="store_true", help="interpolation control only")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")  # headless by default
    from handsdk.demo import run_demo

    run_demo(args.out, task=args.task, seed=args.seed, learned=not args.no_learned)
    return 0
