"""Seed 004's pull on the simulated TWENDY-ONE: the planner searches a motion through the
forward model, keeping the states the evaluator calls stable, and the Pull skill runs it,
re-planning when the measured touch state departs from the prediction.

    python examples/pull.py [--task pull|roll] [--offset-mm X Y] [--mode replan|online]
"""

from __future__ import annotations

import argparse

import torch

from handsdk.pull.demonstrations import OBJECT_MASS
from handsdk.pull.evaluation import run_skill_trial
from handsdk.pull.shipped import load_planner
from handsdk.regrasp.features import MOTORS
from handsdk.sim.config import ObjectConfig
from handsdk.sim.tasks.twendy_regrasp import RegraspPostures, regrasp_rig
from handsdk.skills.pull import PlannedManipulation, Pull, Roll


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default="pull", choices=("pull", "roll"))
    parser.add_argument("--size", type=float, default=0.035, help="sphere diameter, m")
    parser.add_argument("--offset-mm", type=float, nargs=2, default=(0.0, 0.0))
    parser.add_argument("--mode", default="replan", choices=("replan", "online"))
    args = parser.parse_args()
    torch.set_num_threads(1)
    planner = load_planner(args.task)
    skills: list[PlannedManipulation] = []

    def skill(postures: RegraspPostures) -> PlannedManipulation:
        cls = Pull if args.task == "pull" else Roll
        skills.append(cls(planner, postures.goal[list(MOTORS)], mode=args.mode))
        return skills[-1]

    offset = (args.offset_mm[0] * 1e-3, args.offset_mm[1] * 1e-3, 0.0)
    with regrasp_rig(ObjectConfig(shape="sphere", size=args.size, mass=OBJECT_MASS)) as rig:
        success = run_skill_trial(rig, args.task, args.size, offset, skill)
    done = skills[-1]
    print(f"{args.task}: {done.info.steps} steps, {done.replans} re-plans, {done.info.reason.value}")
    print(f"outcome: {'success' if success else 'failure'}")


if __name__ == "__main__":
    main()
