"""Regenerate the roll-stick data: the filtered action set and random-action transitions.

    MUJOCO_GL=egl .venv/bin/python scripts/collect_roll_stick.py --n 2250 --out /work/scratch/roll_stick.npz
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from handsdk.roll_stick.actions import filter_actions
from handsdk.roll_stick.data import collect
from handsdk.roll_stick.scene import RollScene


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--n", type=int, default=2250, help="transitions (seed 003: 2250)")
    parser.add_argument("--object", default="stick")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", required=True, help="transitions .npz; the action set goes beside it")
    args = parser.parse_args()
    scene = RollScene(args.object, seed=args.seed)
    start = time.perf_counter()
    action_set = filter_actions(scene)
    print(f"filtered {len(action_set)} of {action_set.grid_size:,} postures in {time.perf_counter() - start:.1f} s")
    np.save(args.out.removesuffix(".npz") + "_actions.npy", action_set.actions)
    start = time.perf_counter()
    data = collect(scene, action_set.actions, args.n, seed=args.seed)
    data.save(args.out)
    print(f"{len(data)} transitions in {time.perf_counter() - start:.0f} s, failure rate {data.failure_rate:.1%}")


if __name__ == "__main__":
    main()
