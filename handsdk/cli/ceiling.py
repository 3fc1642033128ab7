"""``handsdk ceiling``: how well the demonstrations' own corrections do at the true offset, the
bound on cloning them (:mod:`handsdk.demonstrations.ceiling`).

    handsdk ceiling --data demos wide --tasks twist push --trials 20 --seed 0 --offset-error-mm 0 1 2

The offsets are the ones ``handsdk eval --seed S --offset-mm W`` draws, so the table pairs with
its success table. Trials whose start grasp does not hold are not counted, as in ``eval``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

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
    from handsdk.data.episode import open_episodes
    from handsdk.demonstrations.ceiling import ceiling_outcomes
    from handsdk.evaluation.protocols import grid_axis, random_offsets
    from handsdk.interfaces.errors import ConfigurationError
    from handsdk.skills.base import task_parameter
    from handsdk.skills.correction_map import CorrectionMap, OffsetEstimator, save_correction_maps
    from handsdk.skills.postures.cache import PostureCache

    try:
        obj = args.object
        # read once: every task's map and the estimator are built from the same episodes (none:
        # hand on the folders, so the error names them)
        episodes = [ep for root in args.data for ep in open_episodes(root)] or args.data
        maps = {t: CorrectionMap.from_episodes(episodes, t, args.neighbours) for t in args.tasks}
        estimator = OffsetEstimator.fit(episodes) if args.estimate or args.save else None
        # per task: translate runs on its own postures
        cache = PostureCache(files=args.postures, grasp_force=args.grasp_force)
    except ConfigurationError as err:
        print(f"handsdk ceiling: {err}", file=sys.stderr)
        return 2
    if args.grid is None:
        offsets = random_offsets(args.trials, args.offset_mm / 1000, args.seed)
        where = f"seed {args.seed}, +-{args.offset_mm:g} mm"
    else:
        axis = grid_axis(args.grid / 1000)
        offsets = np.array([(x, y, 0.0) for y in axis for x in axis])
        where = f"2.5 mm grid over +-{args.grid:g} mm"
    rows, records = [], []
    located_by: list[tuple[str, float, OffsetEstimator | None]] = [
        (f"{e:g}", e, None) for e in args.offset_error_mm]
    located_by += [("estimated from the sensors", 0.0, estimator)] if args.estimate and estimator else []
    for label, error, est in located_by:
        cells = []
        for task, correction_map in maps.items():
            outcomes = ceiling_outcomes(correction_map, cache.get(obj, task), task, offsets, obj.config(),
                                        offset_error=error / 1000, seed=args.seed, estimator=est,
                                        encoder_error=args.encoder_error)
            grasped = [o for o in outcomes if o.grasped]
            cells.append(f"{sum(o.success for o in grasped)}/{len(grasped)}")
            records += [{**json.loads(o.to_json()), "task_name": task} for o in outcomes]
            print(f"  {task}, offset error {label} mm: {cells[-1]}", file=sys.stderr)
        rows.append(f"| {label} | " + " | ".join(cells) + " |")
    counts = ", ".join(f"{t}: {len(m.places)} demonstrations" for t, m in maps.items())
    print(f"Demonstrations' corrections at the located offset ({obj.name}, {where}; {counts}; "
          "success of the grasped trials)\n")
    print("| offset error, mm | " + " | ".join(args.tasks) + " |")
    print("|---|" + "---|" * len(args.tasks))
    print("\n".join(rows))
    if args.save is not None and estimator is not None:  # fitted whenever --save is given
        source = f"handsdk ceiling --data {' '.join(map(str, args.data))} --neighbours {args.neighbours}"
        paths = save_correction_maps(args.save, {task_parameter(t): m for t, m in maps.items()}, estimator, source)
        print(f"wrote {paths[0]} and {paths[1]}", file=sys.stderr)
    if args.json is not None:
        args.json.write_text(json.dumps(records, indent=1))
    return 0
