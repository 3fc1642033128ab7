"""``handsdk ceiling``: how well the demonstrations' own corrections do at the true offset, the
bound on cloning them (:func:`handsdk.evaluation.run.ceiling`).

    handsdk ceiling --data demos wide --tasks twist push --trials 20 --seed 0 --offset-error-mm 0 1 2

The offsets are the ones ``handsdk eval --seed S --offset-mm W`` draws, so the table pairs with
its success table. Trials whose start grasp does not hold are not counted, as in ``eval``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from handsdk.cli._options import add_encoder_error_argument, add_object_argument, add_postures_arguments


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("ceiling", help="success of the demonstrations' corrections at the true offset "
                                       "(the bound on cloning them)")
    p.add_argument("--data", nargs="+", type=Path, required=True, help="handsdk collect folders")
    p.add_argument("--tasks", nargs="+", default=["twist", "push"],
                   help="twist, push, translate (on its own postures) or numbers in [-1, 1]")
    add_object_argument(p)
    add_postures_arguments(p)
    p.add_argument("--trials", type=int, default=20, help="random offsets per task")
    p.add_argument("--offset-mm", "--half-width", type=float, default=5.0, metavar="MM",
                   help="offsets uniform in +-this in x and y (default 5)")
    p.add_argument("--seed", type=int, default=0, help="as handsdk eval --seed: the same offsets")
    p.add_argument("--grid-mm", "--grid", type=float, nargs="?", const=7.5, default=None, metavar="HALF_WIDTH_MM",
                   dest="grid",
                   help="instead of random offsets, every position of the 2.5 mm grid over +-this "
                        "(one trial each: interpolation is open loop, repeats would be identical)")
    p.add_argument("--offset-error-mm", type=float, nargs="+", default=[0.0],
                   help="s.d. of the error put on the offset before looking up the correction")
    p.add_argument("--neighbours", type=int, default=4, help="nearest demonstrations blended")
    add_encoder_error_argument(p)
    p.add_argument("--estimate", action="store_true",
                   help="add a row locating the object from the start grasp's taxels, F/T and joints "
                        "(ridge regression fitted on the --data episodes' first steps)")
    p.add_argument("--json", type=Path, default=None, help="also write every outcome here")
    p.add_argument("--save", type=Path, default=None, metavar="STEM",
                   help="also save the clone (the --tasks' maps and the estimator) as STEM.safetensors + "
                        "STEM.json, for handsdk eval --controller STEM")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from handsdk.cli._options import validated
    from handsdk.evaluation.run import CeilingRun, ceiling

    config = validated(
        CeilingRun, data=tuple(args.data), tasks=tuple(args.tasks), object=args.object.name,
        postures=tuple(args.postures), grasp_force=args.grasp_force, trials=args.trials,
        half_width=args.offset_mm / 1000, grid_half_width=None if args.grid is None else args.grid / 1000,
        seed=args.seed, offset_errors=tuple(e / 1000 for e in args.offset_error_mm), neighbours=args.neighbours,
        encoder_error=args.encoder_error, estimate=args.estimate, save=args.save)
    table = ceiling(config)
    counts = ", ".join(f"{t}: {n} demonstrations" for t, n in table.demonstrations.items())
    print(f"Demonstrations' corrections at the located offset ({args.object.name}, {table.where}; {counts}; "
          "success of the grasped trials)\n")
    print("| offset error, mm | " + " | ".join(args.tasks) + " |")
    print("|---|" + "---|" * len(args.tasks))
    for label, cells in table.rows:
        print(f"| {label} | " + " | ".join(f"{successes}/{grasped}" for successes, grasped in cells) + " |")
    if table.saved:
        print(f"wrote {table.saved[0]} and {table.saved[1]}", file=sys.stderr)
    if args.json is not None:
        args.json.write_text(json.dumps(table.records, indent=1))
    return 0
