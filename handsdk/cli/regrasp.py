"""``handsdk regrasp``: seed 000's learned regrasp on the simulated TWENDY-ONE.

    handsdk regrasp gather --out demos --trials 20 --budget-s 600
    handsdk regrasp size --demos demos
    handsdk regrasp train --demos demos --out run [--preset paper]
    handsdk regrasp eval --policies run/policies --protocol table2 --variants size no_size --trials 5
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from handsdk.regrasp.policy import RegraspPolicy


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("regrasp", help="seed 000's regrasp: glove demonstrations, size from the grasp, "
                                       "controller, autoencoder, PCA, evaluation")
    cmds = p.add_subparsers(dest="regrasp_command", required=True, metavar="STEP")
    g = cmds.add_parser("gather", help="glove demonstrations of spheres and cylinders of 20, 40, 60 mm")
    g.add_argument("--out", type=Path, required=True)
    g.add_argument("--trials", type=int, default=10, help="trials per object")
    g.add_argument("--budget-s", type=float, default=None, help="stop starting rounds after this many s")
    g.add_argument("--seed", type=int, default=0)
    s = cmds.add_parser("size", help="the size read from each demonstration's grasp against the truth")
    s.add_argument("--demos", type=Path, required=True)
    t = cmds.add_parser("train", help="the Table I autoencoders (Fig. 10) and every controller variant")
    t.add_argument("--demos", type=Path, required=True)
    t.add_argument("--out", type=Path, required=True)
    t.add_argument("--preset", choices=("default", "paper"), default="default",
                   help="default: the seed's rates, short epochs; paper: the seed's epochs")
    t.add_argument("--variants", nargs="+", default=None, help="controller variants (default: all)")
    t.add_argument("--sae-features", nargs="*", type=int, default=None,
                   help="Table I autoencoders to train (default: all; none with no values)")
    t.add_argument("--seed", type=int, default=0)
    e = cmds.add_parser("eval", help="trained variants (and interpolation) on one of the seed's protocols")
    e.add_argument("--policies", type=Path, nargs="+", required=True,
                   help="the train steps' policies folders (a variant is taken from the first that has it)")
    e.add_argument("--protocol", choices=("table2", "tactile", "untrained", "table3"), required=True)
    e.add_argument("--variants", nargs="+", required=True, help="policy names; 'interpolation' for the baseline")
    e.add_argument("--trials", type=int, default=5, help="random held-out placements per object")
    e.add_argument("--seed", type=int, default=0)
    e.add_argument("--json", type=Path, default=None, help="write every trial here")
    e.add_argument("--bridge", action="store_true",
                   help="in the loop over the twendy-bridge driver against its emulator (real time; learned only)")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from handsdk.regrasp import experiments as ex

    if args.regrasp_command == "gather":
        from handsdk.regrasp.demonstrations import gather

        report = gather(args.out, args.trials, seed=args.seed, budget_s=args.budget_s)
        for label, (ok, n) in report.by_object.items():
            print(f"{label:14s} {ok:3d} of {n:3d} demonstrations succeeded")
        print(f"{report.successes} of {report.trials} in {report.wall_s:.0f} s; episodes in {args.out}")
    elif args.regrasp_command == "size":
        print(f"{'object':14s} {'n':>3s} {'true mm':>8s} {'read mm':>8s} {'sd mm':>6s} {'error mm':>8s}")
        for r in ex.size_table(args.demos):
            print(f"{r.object:14s} {r.n:3d} {r.true_mm:8.1f} {r.estimated_mm:8.1f} {r.std_mm:6.1f} "
                  f"{r.estimated_mm - r.true_mm:+8.1f}")
    elif args.regrasp_command == "train":
        import torch

        torch.set_num_threads(1)  # networks this small gain nothing from more threads
        summary = ex.train_all(args.demos, args.out, args.preset, args.variants or tuple(ex.VARIANTS),
                               args.sae_features, seed=args.seed)
        print(json.dumps(summary, indent=1))
    else:
        from handsdk.regrasp.policy import RegraspPolicy

        def find(name: str) -> Path:
            folders: list[Path] = args.policies
            return next((d / name for d in folders if (d / f"{name}.json").is_file()), folders[0] / name)

        policies = {v: None if v == "interpolation" else RegraspPolicy.load(find(v)) for v in args.variants}
        if args.bridge:
            return _bridge(policies, args.protocol, args.trials, args.seed)
        results = ex.evaluate(policies, args.protocol, args.trials, args.seed)
        print(f"{ex.PROTOCOLS[args.protocol][1]}; {args.trials} held-out placements per object")
        print(f"{'variant':14s} {'success':>8s} {'dropped':>8s} {'turn deg':>9s} {'max F N':>8s} {'size mm':>8s}")
        for name, rs in results.items():
            ok = sum(r.success for r in rs)
            drop = sum(not r.held for r in rs)
            print(f"{name:14s} {ok:3d}/{len(rs):<4d} {drop:8d} {sum(r.turn_end_deg for r in rs) / len(rs):9.0f} "
                  f"{max(r.max_force_n for r in rs):8.1f} {sum(r.estimated_size for r in rs) / len(rs) * 1e3:8.1f}")
        if args.json is not None:
            args.json.write_text(json.dumps(ex.results_json(results), indent=1))
    return 0


def _bridge(policies: dict[str, RegraspPolicy | None], protocol: str, trials: int, seed: int) -> int:
    from handsdk.regrasp import experiments as ex
    from handsdk.regrasp.bridge import run_bridge_trial
    from handsdk.regrasp.evaluation import placements
    from handsdk.skills.regrasp import Regrasp

    plan = placements(ex.PROTOCOLS[protocol][0], trials, seed)
    print(f"{ex.PROTOCOLS[protocol][1]} over the twendy-bridge driver; {trials} held-out placements per object")
    for name, policy in policies.items():
        if policy is None:
            continue  # interpolation is not run over the bridge
        results = []
        for k, trial in enumerate(plan):
            skill = Regrasp(policy, shape=trial.shape)
            results.append(run_bridge_trial(trial, skill, seed * 1000 + k))
        print(f"{name:14s} {sum(r[0] for r in results)}/{len(results)} success, "
              f"{sum(not r[1] for r in results)} dropped")
    return 0
