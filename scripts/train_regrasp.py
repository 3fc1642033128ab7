"""Rebuild the shipped regrasp network (``handsdk/models/weights/regrasp/size``): gather seed 000's
glove demonstrations on the simulated TWENDY-ONE (unless ``--demos`` has them), train the chosen
variant, and write it into the package.

    python scripts/train_regrasp.py --demos /tmp/regrasp_demos --trials 30 --budget-s 600 \\
        --variant size [--preset paper]

``handsdk regrasp train`` trains every variant of the seed's tables; this script ships one.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
from pathlib import Path

import torch

from handsdk.data.episode import episode_paths
from handsdk.regrasp.demonstrations import gather
from handsdk.regrasp.experiments import VARIANTS, train_all
from handsdk.skills.regrasp import WEIGHTS


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--demos", type=Path, required=True)
    p.add_argument("--trials", type=int, default=30, help="glove trials per object when gathering")
    p.add_argument("--budget-s", type=float, default=600.0)
    p.add_argument("--variant", choices=sorted(VARIANTS), default="size")
    p.add_argument("--preset", choices=("default", "paper"), default="default")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    torch.set_num_threads(1)
    if not episode_paths(args.demos, include_partial=False):
        report = gather(args.demos, args.trials, seed=1, budget_s=args.budget_s)
        print(f"gathered {report.successes} successful of {report.trials} demonstrations")
    needs_sae = VARIANTS[args.variant][0].features == "sae"
    with tempfile.TemporaryDirectory() as tmp:
        sae = (VARIANTS[args.variant][0].n_features,) if needs_sae else ()
        train_all(args.demos, Path(tmp), args.preset, (args.variant,), sae, seed=args.seed)
        for suffix in (".safetensors", ".json"):
            shutil.copy(Path(tmp) / "policies" / f"{args.variant}{suffix}", WEIGHTS.with_suffix(suffix))
    print(f"wrote {WEIGHTS}.safetensors and .json ({args.variant}, preset {args.preset})")


if __name__ == "__main__":
    main()
