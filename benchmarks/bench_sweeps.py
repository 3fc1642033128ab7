"""Wall time of one seeded evaluation run on 2 Ray workers against 1 (issue 45: goal >= 1.8x on 2 cores).

The same evaluation (interpolation control, the push task, ``--trials`` success trials) runs
twice in one process, one after the other: in this process (``--workers 1``, the default) and
on a local Ray pool of two workers (``--workers 2``). The second wall time includes starting and
stopping the pool, as a user's run does. Prints both, their ratio and whether the two gave the
same outcomes. The ratio only means something on an
otherwise idle machine with at least 2 cores.

Run: ``.venv/bin/python benchmarks/bench_sweeps.py [--trials N]``
"""

from __future__ import annotations

import argparse
import os
import time

from handsdk.evaluation import protocols
from handsdk.evaluation.protocols import EvalConfig, evaluate
from handsdk.evaluation.report import outcome_record
from handsdk.skills.base import PUSH
from handsdk.sweeps import SweepOptions


def timed(config: EvalConfig, workers: int) -> tuple[float, list[dict[str, object]]]:
    sweep = SweepOptions(workers=workers)
    start = time.perf_counter()
    results = evaluate([protocols.interpolation_controller()], config, quiet=True, sweep=sweep)
    return time.perf_counter() - start, [outcome_record(o) for o in results.outcomes]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=24, help="success trials of the evaluation")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    config = EvalConfig(tasks=(PUSH,), objects=("sphere_40",), trials=args.trials, seed=args.seed)
    os.environ.setdefault("OMP_NUM_THREADS", "1")  # one thread per worker, as the trials' own runs use
    one, expected = timed(config, 1)
    two, outcomes = timed(config, 2)
    print(f"{args.trials} trials on {os.cpu_count()} cores: 1 worker (this process) {one:.1f} s,"
          f" 2 Ray workers {two:.1f} s")
    differ = [i for i, (a, b) in enumerate(zip(expected, outcomes, strict=True)) if a != b]
    print(f"2 workers against 1: {one / two:.2f}x (goal >= 1.8x); trials whose outcomes differ: {differ or 'none'}")


if __name__ == "__main__":
    main()
