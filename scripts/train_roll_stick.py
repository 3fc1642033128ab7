"""Train seed 003's dynamics ensemble, with and without joint torques, and print Table 1.

    .venv/bin/python scripts/train_roll_stick.py /work/scratch/roll_stick.npz \
        --out handsdk/models/weights/roll_stick

The data: ``scripts/collect_roll_stick.py`` (its action set is read from ``<data>_actions.npy``).
A split of 80 / 20 as the seed's 1800 / 450.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch

from handsdk.roll_stick.data import SIM_GRASP_STRENGTH, Transitions
from handsdk.roll_stick.model import TrainConfig, table1_errors, train
from handsdk.roll_stick.weights import DynamicsCard, input_names, save_dynamics


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("data", help="transitions .npz")
    parser.add_argument("--out", required=True, help="folder for dynamics.* and dynamics_torque.*")
    parser.add_argument("--epochs", type=int, default=TrainConfig.epochs)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    data = Transitions.load(args.data)
    actions = np.load(args.data.removesuffix(".npz") + "_actions.npy")
    train_set, test_set = data.split(0.2, seed=args.seed)
    print(f"{len(data)} transitions ({data.failure_rate:.1%} failed): {len(train_set)} train, {len(test_set)} test")
    config = TrainConfig(epochs=args.epochs, seed=args.seed)
    for torques, name in ((False, "dynamics"), (True, "dynamics_torque")):
        start = time.perf_counter()
        model = train(train_set, torques, config)
        errors = table1_errors(model, test_set, SIM_GRASP_STRENGTH)
        card = DynamicsCard(
            n_in=model.n_in, torques=torques, inputs=input_names(torques), grasp_strength=SIM_GRASP_STRENGTH,
            actions=actions.tolist(),
            data={"transitions": len(data), "train": len(train_set), "test": len(test_set),
                  "failure_rate": data.failure_rate, "object": "stick", "source": "MuJoCo, scripts/collect_roll_stick.py"},
            metrics={k: [v[0], v[1]] for k, v in errors.items() if np.isfinite(v[0])},
            training={"epochs": config.epochs, "batch": config.batch, "lr": config.lr, "seed": config.seed})
        save_dynamics(Path(args.out) / name, model, card, dtype="float16")
        print(f"{name} (torques: {torques}) in {time.perf_counter() - start:.0f} s")
        for key, (mean, se) in errors.items():
            print(f"  {key:17s} {mean:.3f} +- {se:.3f}")


if __name__ == "__main__":
    main()
