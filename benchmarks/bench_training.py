"""Training and inference speed of the learned controllers against the 10 ms control period.

For each architecture: one optimiser step of the quick preset on the CPU (batch and window as
the preset has them), as steps per second and as a ratio of the step's time to the 10 ms control
period; and one closed-loop control step through :class:`ControllerPolicy` (normalise, predict,
denormalise; batch 1, LSTM state carried), as a ratio to the 10 ms period (below 1 fits the
loop). One torch thread, so numbers compare across machines shared with other work.

Run: ``.venv/bin/python benchmarks/bench_training.py [--arch seed002-III ...] [--steps N]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from handsdk.models.card import ModelCard
from handsdk.models.contract import INPUT_SHAPES, build_target
from handsdk.models.policy import ControllerPolicy
from handsdk.models.registry import build
from handsdk.training.config import preset
from handsdk.training.trainer import masked_mse

PERIOD = 0.010  # s, the seeds' control and sampling period (100 Hz)


def training_step_seconds(name: str, n_steps: int) -> tuple[float, int, tuple[int, ...]]:
    """Mean seconds per optimiser step of the quick preset, on random data in the contract."""
    torch.manual_seed(0)
    net = build(name).train()
    cfg = preset("quick", name)
    lead = (cfg.batch_size, cfg.window or 100) if net.is_recurrent else (cfg.batch_size,)
    batch = {k: torch.rand(*lead, *s) * 2 - 1 for k, s in INPUT_SHAPES.items()}
    batch.update({f"next_{k}": v.clone() for k, v in list(batch.items())})
    mask = torch.ones(lead) if net.is_recurrent else None
    target = build_target(batch, net.output_parts)
    opt = torch.optim.Adam(net.parameters(), lr=cfg.learning_rate)

    def step() -> None:
        prediction, _ = net(batch)
        loss = masked_mse(prediction, target, mask)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()

    step()  # warm-up
    start = time.perf_counter()
    for _ in range(n_steps):
        step()
    return (time.perf_counter() - start) / n_steps, n_steps, lead


def control_step_seconds(name: str, n_steps: int) -> float:
    """Mean seconds per policy call with physical-unit inputs, state carried."""
    torch.manual_seed(0)
    net = build(name)
    policy = ControllerPolicy(net, ModelCard.for_model(name, net))
    rng = np.random.default_rng(0)
    joints, wrench, taxels = rng.uniform(0, 1, 8), rng.normal(0, 1, 12), rng.uniform(0, 2, (2, 24, 3))
    policy(joints, wrench, taxels, task=-1.0)
    start = time.perf_counter()
    for _ in range(n_steps):
        policy(joints, wrench, taxels, task=-1.0)
    return (time.perf_counter() - start) / n_steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arch", nargs="+", default=["seed002-III", "seed002-I", "seed001-I", "seed001-IV"])
    parser.add_argument("--steps", type=int, default=10, help="training steps timed per architecture")
    parser.add_argument("--control-steps", type=int, default=300, help="policy calls timed per architecture")
    args = parser.parse_args()
    torch.set_num_threads(1)
    print(f"torch {torch.__version__}, 1 CPU thread, control period {PERIOD * 1e3:.0f} ms")
    for name in args.arch:
        seconds, n, lead = training_step_seconds(name, args.steps)
        print(
            f"{name:12s} train step (batch {'x'.join(map(str, lead))}): {1 / seconds:7.2f} steps/s,"
            f" {seconds * 1e3:8.1f} ms vs {PERIOD * 1e3:.0f} ms period, ratio {seconds / PERIOD:7.2f} (N={n})"
        )
        latency = control_step_seconds(name, args.control_steps)
        print(
            f"{name:12s} control step (policy, batch 1): {latency * 1e3:6.3f} ms vs {PERIOD * 1e3:.0f} ms period,"
            f" ratio {latency / PERIOD:5.3f} (N={args.control_steps})"
        )


if __name__ == "__main__":
    main()
