"""``handsdk pull``: seed 004's planned pull and roll on the simulated TWENDY-ONE.

    handsdk pull eval --task pull --size 0.035 --offsets 5 --mode replan
    handsdk pull metrics

``eval`` runs each start offset (the stage's centre and 6 mm to either side, then random ones
within 6 mm) with the planned skill and with interpolation control, and prints both success
rates; ``metrics`` prints what the shipped models' cards measured.
"""

from __future__ import annotations

import argparse
import json


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("pull", help="seed 004: the planned pull and roll against interpolation; the models' metrics")
    actions = p.add_subparsers(dest="action", required=True)
    e = actions.add_parser("eval", help="planned skill vs interpolation control over start offsets")
    e.add_argument("--task", default="pull", choices=("roll", "pull"))
    e.add_argument("--size", type=float, default=0.035, help="sphere diameter, m")
    e.add_argument("--offsets", type=int, default=5, help="start offsets (the first 5 are the seed's positions)")
    e.add_argument("--mode", default="replan", choices=("replan", "online"))
    e.add_argument("--beam", type=int, default=1, help="beam width (1: greedy)")
    e.add_argument("--seed", type=int, default=0)
    actions.add_parser("metrics", help="the shipped models' measured quality")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    if args.action == "metrics":
        return _metrics()
    import numpy as np
    import torch

    from handsdk.pull.evaluation import compare_skills
    from handsdk.pull.shipped import load_planner
    from handsdk.pull.tasks import START_OFFSETS
    from handsdk.regrasp.features import MOTORS
    from handsdk.skills.pull import Pull, Roll

    torch.set_num_threads(1)
    rng = np.random.default_rng(args.seed)
    offsets = list(START_OFFSETS[: args.offsets])
    while len(offsets) < args.offsets:
        x, y = rng.uniform(-0.006, 0.006, 2)
        offsets.append((float(x), float(y), 0.0))
    planner = load_planner(args.task, beam=args.beam)
    cls = Pull if args.task == "pull" else Roll
    result = compare_skills(args.task, args.size, offsets,
                            lambda p: cls(planner, p.goal[list(MOTORS)], mode=args.mode), seed=args.seed)
    for offset, ok_p, ok_i in zip(result.offsets, result.planned, result.interpolation, strict=True):
        print(f"offset ({offset[0] * 1e3:+.1f}, {offset[1] * 1e3:+.1f}) mm: planned {'ok' if ok_p else 'FAIL'}, "
              f"interpolation {'ok' if ok_i else 'FAIL'}")
    n = len(offsets)
    failed_i = n - sum(result.interpolation)
    print(f"{args.task} {args.size * 1e3:.0f} mm, {args.mode}: planned {sum(result.planned)}/{n}, interpolation "
          f"{sum(result.interpolation)}/{n}; planned where interpolation fails: "
          f"{sum(p for p, i in zip(result.planned, result.interpolation, strict=True) if not i)}/{failed_i}")
    return 0


def _metrics() -> int:
    from handsdk.interfaces.errors import ConfigurationError
    from handsdk.pull.weights import load_arrays, shipped

    for name, kind in (("roll_forward", "forward_model"), ("pull_forward", "forward_model"),
                       ("roll_thresholds", "thresholds"), ("pull_thresholds", "thresholds"),
                       ("roll_svm", "svm"), ("pull_svm", "svm")):
        try:
            _, card = load_arrays(shipped(name), kind)  # type: ignore[arg-type]
        except ConfigurationError as err:
            print(f"{name}: {err}")
            continue
        metrics = {k: v for k, v in card.metrics.items() if not k.startswith("curve_")}
        print(f"{name}: data {json.dumps(card.data)}; metrics {json.dumps(metrics)}")
    return 0
