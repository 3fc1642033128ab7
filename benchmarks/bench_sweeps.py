"""Wall time of one seeded evaluation run on 2 Ray workers against 1 (issue 45: goal >= 1.8x on 2 cores).

The same evaluation (interpolation control, the push task, ``--trials`` success trials) runs
twice in one process, one after the other: in this process (``--workers 1``, the default) and
on a local Ray pool of two workers (``--workers 2``). The second wall time includes starting and
stopping the pool, as a user's run does. Prints both, their ratio, the ratio of trials per
second once the pool runs (first trial's end to last's: what more trials approach), and whether
the two gave the same outcomes. The ratio only means something on an
otherwise idle machine with at least 2 cores.

Run: ``.venv/bin/python benchmarks/bench_sweeps.py [--trials N]``
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import dataclass

from handsdk.evaluation import protocols
from handsdk.evaluation.protocols import EvalConfig, evaluate
from handsdk.evaluation.report import outcome_record
from handsdk.skills.base import PUSH
from handsdk.sweeps import SweepOptions


@dataclass
class Timing:
    wall: float  # s, the whole evaluation, the pool's start included
    steady: float  # trials per s between the first trial's end and the last's (the pool running)
    outcomes: list[dict[str, object]]


def timed(config: EvalConfig, workers: int) -> Timing:
    ends: list[float] = []
    start = time.perf_counter()
    results = evaluate([protocols.interpolation_controller()], config, quiet=True,
                       sweep=SweepOptions(workers=workers), on_outcome=lambda _: ends.append(time.perf_counter()))
    wall = time.perf_counter() - start
    return Timing(wall, (len(ends) - 1) / (ends[-1] - ends[0]), [outcome_record(o) for o in results.outcomes])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=24, help="success trials of the evaluation")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    config = EvalConfig(tasks=(PUSH,), objects=("sphere_40",), trials=args.trials, seed=args.seed)
    os.environ.setdefault("OMP_NUM_THREADS", "1")  # one thread per worker, as the trials' own runs use
    one, two = timed(config, 1), timed(config, 2)
    differ = [i for i, (a, b) in enumerate(zip(one.outcomes, two.outcomes, strict=True)) if a != b]
    print(f"{args.trials} trials on {os.cpu_count()} cores: 1 worker (this process) {one.wall:.1f} s,"
          f" 2 Ray workers {two.wall:.1f} s (the pool's start included)")
    print(f"2 workers against 1: {one.wall / two.wall:.2f}x wall time (goal >= 1.8x), {two.steady / one.steady:.2f}x"
          f" trials per second once running ({one.steady:.2f} -> {two.steady:.2f}); trials whose outcomes differ:"
          f" {differ or 'none'}")

if __name__ == "__main__":
    main()
