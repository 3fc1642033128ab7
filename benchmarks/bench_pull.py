"""Seed 004's planner: one planning step (all 3^7 = 2187 successors through the forward model and
the threshold evaluator's kinematic features, in one batch) against the 10 ms control period, and
a whole planned motion against the motion's own duration.

    .venv/bin/python benchmarks/bench_pull.py [--task roll|pull] [--repeats 50]

Needs the shipped models (scripts/train_pull.py). Prints times and ratios; never fails.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
import torch

from handsdk.pull.features import simple_features
from handsdk.pull.planner import MOVES
from handsdk.pull.shipped import load_planner
from handsdk.pull.tasks import FORWARD_MODEL_SIZE, task_postures
from handsdk.regrasp.features import MOTORS

CONTROL_PERIOD = 0.010  # s, seed 004's sampling


def _timed(fn: object, repeats: int) -> tuple[float, float]:
    wall, cpu = [], []
    for _ in range(repeats):
        w, c = time.perf_counter(), time.process_time()
        fn()  # type: ignore[operator]
        wall.append(time.perf_counter() - w)
        cpu.append(time.process_time() - c)
    return float(np.median(wall)), float(np.median(cpu))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default="roll", choices=("roll", "pull"))
    parser.add_argument("--repeats", type=int, default=50)
    parser.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    planner = load_planner(args.task)
    postures = task_postures(args.task, FORWARD_MODEL_SIZE)
    start, goal = postures.start[list(MOTORS)], postures.goal[list(MOTORS)]
    touch = np.zeros(14)
    cur = np.repeat(start[None], len(MOVES), axis=0)
    nxt = np.clip(cur + planner.step * MOVES, planner.lower, planner.upper)
    h = np.repeat(touch[None], len(MOVES), axis=0)
    print(f"load {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs; torch threads {args.threads}; {args.task}")
    parts = {
        "forward model, 2187 successors": lambda: planner.model.predict(cur, nxt, h),
        "evaluator features, 2187 successors": lambda: simple_features(nxt, h),
        "one planning step (both, and the choice)": lambda: planner.next_state(start, touch, goal),
    }
    for name, fn in parts.items():
        wall, cpu = _timed(fn, args.repeats)
        print(f"{name}: {wall * 1e3:.2f} ms wall, {cpu * 1e3:.2f} ms CPU = {wall / CONTROL_PERIOD:.2f} control "
              f"periods in wall time, {cpu / CONTROL_PERIOD:.2f} in CPU time")
    w, c = time.perf_counter(), time.process_time()
    plan = planner.plan(start, touch, goal)
    wall, cpu = time.perf_counter() - w, time.process_time() - c
    motion = (len(plan.motors) - 1) * CONTROL_PERIOD
    print(f"whole plan: {len(plan.motors) - 1} steps ({motion:.2f} s of motion, reached {plan.reached}, "
          f"{plan.blocked} blocked) in {wall:.2f} s wall, {cpu:.2f} s CPU = {wall / max(motion, 1e-9):.2f}x the motion "
          f"in wall time, {cpu / max(motion, 1e-9):.2f}x in CPU time")


if __name__ == "__main__":
    main()
