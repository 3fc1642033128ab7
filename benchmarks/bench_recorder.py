"""Recording the full sim rig at 100 Hz: what the recorder costs, against the control period.

The seeds' rig on MuJoCo (Allegro hand, 2 x 24 tri-axial taxels, 2 F/T sensors, stage) runs a
hold controller; the same loop is timed without and with the recorder in one run, in alternating
blocks of 100 steps. The recorder's cost includes reading the stage, which ``rig.observe()`` does
not.

    .venv/bin/python benchmarks/bench_recorder.py [--steps 3000]

Prints the recorder's cost per step (mean and worst, flushes included) as a ratio to the 10 ms
control period (goal: under 0.05), and the recording loop's speed as a ratio to real time.
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np

from handsdk.config import seed_rig_config
from handsdk.data import Recorder
from handsdk.interfaces.hand import hold_target
from handsdk.rig import Rig


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000, help="control steps (100 Hz) per run")
    args = parser.parse_args()
    n = args.steps
    block = 100  # bare and recorded blocks alternate, so load from other processes hits both alike
    costs = np.empty(n)
    bare = recorded = 0.0
    with Rig.from_config(seed_rig_config()) as rig, tempfile.TemporaryDirectory() as out:
        target = hold_target(rig.observe().hand)
        with Recorder(rig, out, progress=False) as recorder, recorder.episode(task="bench") as ep:
            for start in range(0, n, block):
                t0 = time.perf_counter()
                for _ in range(block):
                    rig.observe()
                    rig.hand.command(target)
                    rig.tick()
                t1 = time.perf_counter()
                for k in range(start, start + block):
                    obs = rig.observe()
                    sent = rig.hand.command(target)
                    t = time.perf_counter()
                    ep.record(obs, sent)
                    costs[k] = time.perf_counter() - t
                    rig.tick()
                bare += t1 - t0
                recorded += time.perf_counter() - t1
        period = rig.period
    simulated = n * period
    print(f"recorder cost per step vs control period: mean {costs.mean() * 1e6:.0f} us vs "
          f"{period * 1e6:.0f} us, ratio {costs.mean() / period:.4f} (N={n})")
    print(f"recorder worst step (a flush) vs control period: {costs.max() * 1e6:.0f} us vs "
          f"{period * 1e6:.0f} us, ratio {costs.max() / period:.4f}; p99 {np.percentile(costs, 99) * 1e6:.0f} us")
    print(f"sim rig loop, recording vs not: {recorded:.3f} s vs {bare:.3f} s, ratio {recorded / bare:.3f} (N={n})")
    print(f"recording the sim rig vs real time: {simulated:.1f} s recorded in {recorded:.2f} s, "
          f"ratio {simulated / recorded:.1f}x real time")


if __name__ == "__main__":
    main()
