"""Dataset loading rate against what a training step consumes, in samples per second.

Records a few episodes of the seeds' MuJoCo rig, builds the per-step dataset, and times in one
run: (a) a DataLoader epoch (batch 64, shuffled, no workers), (b) the dataset's own ``batch()``,
and (c) training steps (forward, backward, Adam) of a seed-001-sized CNN stand-in on the same
batches. A ratio above 1 means loading keeps up with training.

    .venv/bin/python benchmarks/bench_dataset.py [--episodes 8] [--steps 400]
"""

from __future__ import annotations

import argparse
import tempfile
import time

import torch
from torch import nn
from torch.utils.data import DataLoader

from handsdk.config import seed_rig_config
from handsdk.controllers import as_policy, resolve
from handsdk.data import Recorder, episode_paths
from handsdk.data.datasets import SequenceDataset, TransitionDataset
from handsdk.rig import Rig

BATCH = 64


class _StandIn(nn.Module):
    """Two convolutions per fingertip on the 3x6x5 maps, then a 200-unit layer (seed 001's size)."""

    def __init__(self) -> None:
        super().__init__()
        self.conv = nn.ModuleList(
            nn.Sequential(nn.Conv2d(3, 16, 3, padding=1), nn.ReLU(), nn.Conv2d(16, 32, 3, padding=1), nn.ReLU(),
                          nn.Flatten()) for _ in range(2)
        )
        self.head = nn.Sequential(nn.Linear(2 * 32 * 30 + 8 + 12 + 1, 200), nn.Tanh(), nn.Linear(200, 8))

    def forward(self, b: dict[str, torch.Tensor]) -> torch.Tensor:
        maps = [conv(b["tactile"][:, i]) for i, conv in enumerate(self.conv)]
        return self.head(torch.cat([*maps, b["joints"], b["wrench"], b["task"]], dim=1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=8)
    parser.add_argument("--steps", type=int, default=400, help="per episode (seed 002: 400 at 100 Hz)")
    args = parser.parse_args()
    torch.set_num_threads(1)
    with tempfile.TemporaryDirectory() as out:
        with Rig.from_config(seed_rig_config()) as rig, Recorder(rig, out, progress=False) as rec:
            for _i in range(args.episodes):
                rec.run_episode(as_policy(resolve("sine", rig=rig)), args.steps, task="twist", task_parameter=-1.0)
        paths = episode_paths(out)
        t0 = time.perf_counter()
        ds = TransitionDataset(paths)
        build = time.perf_counter() - t0
        t0 = time.perf_counter()
        SequenceDataset(paths, normalizer=ds.normalizer)
        build_seq = time.perf_counter() - t0

    n = 0
    t0 = time.perf_counter()
    for batch in DataLoader(ds, batch_size=BATCH, shuffle=True):
        n += batch["joints"].shape[0]
    loader_rate = n / (time.perf_counter() - t0)

    order = torch.randperm(len(ds))
    batches = [order[i:i + BATCH] for i in range(0, len(ds) - BATCH + 1, BATCH)]
    t0 = time.perf_counter()
    for idx in batches:
        ds.batch(idx)
    batch_rate = len(batches) * BATCH / (time.perf_counter() - t0)

    model = _StandIn()
    optimiser = torch.optim.Adam(model.parameters(), lr=1e-3)
    prepared = [ds.batch(idx) for idx in batches]
    t0 = time.perf_counter()
    for b in prepared:
        loss = nn.functional.mse_loss(model(b), b["next_joints"])
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
    train_rate = len(prepared) * BATCH / (time.perf_counter() - t0)

    print(f"dataset build: {len(paths)} episodes, {len(ds)} samples in {build:.2f} s "
          f"({len(ds) / build:.0f} samples/s); sequences in {build_seq:.2f} s")
    print(f"DataLoader vs training step: {loader_rate:.0f} vs {train_rate:.0f} samples/s, "
          f"ratio {loader_rate / train_rate:.1f} (N={n}, batch {BATCH})")
    print(f"dataset.batch() vs training step: {batch_rate:.0f} vs {train_rate:.0f} samples/s, "
          f"ratio {batch_rate / train_rate:.1f} (N={len(batches) * BATCH}, batch {BATCH})")


if __name__ == "__main__":
    main()
