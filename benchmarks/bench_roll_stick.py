"""Roll-stick action choice against the control period, in one run.

1. One action choice of seed 003: the 16-member ensemble over every filtered action from one
   state, the risky ones removed, the nearest-to-goal picked; against the 10 ms control period
   and the 0.3 s move period of the skill.
2. The same plus the gradient refinement (Adam, 100 iterations), and the beam planner
   (horizon 3, width 8).
3. The heat map M(x, y) over the gel at 0.1 mm.

Times are this process's CPU time (``time.process_time``) on one thread, so other work on a
shared machine does not count against them.

    .venv/bin/python benchmarks/bench_roll_stick.py [--repeats 50]

Prints numbers and ratios; never fails.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np
import torch

from handsdk.roll_stick.choice import ActionChooser, heat_map
from handsdk.roll_stick.planner import BeamPlanner
from handsdk.roll_stick.weights import load_dynamics, shipped_dynamics_path

CONTROL_PERIOD = 0.01  # s, the rig's tick
MOVE_PERIOD = 0.3  # s, one move of the skill (RollStick.hold_steps at 100 Hz)


def cpu_time(fn: Callable[[], object], repeats: int) -> float:
    fn()
    start = time.process_time()
    for _ in range(repeats):
        fn()
    return (time.process_time() - start) / repeats


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=50)
    args = parser.parse_args()
    torch.set_num_threads(1)
    model, card = load_dynamics(shipped_dynamics_path("dynamics"))
    chooser = ActionChooser(model, card.action_array(), card.grasp_strength)
    state, angles = np.array([1.6, 0.0, 3.0, 0.05]), np.concatenate([[0.0], card.action_array()[0]])

    def choose() -> int:
        return chooser.towards(chooser.evaluate(state, angles), (0.0, 0.0))

    def refine() -> object:
        return chooser.refine(state, angles, card.action_array()[choose()], (0.0, 0.0))

    planner = BeamPlanner(chooser)
    evaluation = chooser.evaluate(state, angles)
    rows = [(f"one choice (16 models x {len(card.actions)} actions)", cpu_time(choose, args.repeats)),
            ("choice + gradient refinement", cpu_time(refine, max(3, args.repeats // 10))),
            ("beam planner (h 3, w 8)", cpu_time(lambda: planner.plan(state, angles, (0.0, 0.0)), max(3, args.repeats // 5))),
            ("heat map 0.1 mm", cpu_time(lambda: heat_map(evaluation), max(3, args.repeats // 10)))]
    for name, seconds in rows:
        print(f"{name:40s} {seconds * 1e3:8.2f} ms  = {seconds / CONTROL_PERIOD:6.3f} control periods, "
              f"{seconds / MOVE_PERIOD:6.4f} move periods")


if __name__ == "__main__":
    main()
