"""Seed 004's two tasks on the simulated TWENDY-ONE, with their postures and ground-truth judges.

* ``roll``: the sphere from the bottom of the index fingertip to its side (seed 004 Sec. III,
  Fig. 3); the start and goal pinches are seed 000's regrasp postures
  (:func:`handsdk.sim.tasks.twendy_regrasp.regrasp_postures`), judged as seed 000 judges it.
* ``pull``: seed 004 Fig. 9 names it but the text does not describe it. Our definition: from the
  same start pinch (index above, thumb below the sphere), the index curls (PIP and, coupled, DIP
  flex by ``PULL_PIP`` rad) while the thumb's MP and IP follow (``PULL_THUMB`` rad each), so the
  pinch draws the sphere towards the palm. Success: still held by both fingertips and moved at
  least ``PULL_MIN_TRAVEL`` towards the palm (world -x; the palm faces +x). The amounts were chosen
  on the model: they move a 20-60 mm sphere 16-21 mm from every start the stage uses (centre and
  6 mm to either side), while 30% more curl drops the 20 mm sphere (``docs/skills.md``).
"""

from __future__ import annotations

import dataclasses
from typing import Literal

import numpy as np

from handsdk.hands import twendy_one as t1
from handsdk.interfaces.errors import ConfigurationError
from handsdk.sim.tasks.twendy_regrasp import MIN_TURN, RegraspPostures, fingertip_turn, regrasp_postures
from handsdk.sim.twendy_world import TwendyWorld

Task = Literal["roll", "pull"]
TASKS: tuple[Task, ...] = ("roll", "pull")
PULL_PIP = 0.9  # rad the index PIP (and its coupled DIP) curls
PULL_THUMB = 0.45  # rad the thumb MP and IP each flex to follow
PULL_MIN_TRAVEL = 0.012  # m towards the palm
# Seed 004 Sec. V: "either in the center of the fingertip, or 6 mm to either side" (stage frame, m).
START_OFFSETS: tuple[tuple[float, float, float], ...] = (
    (0.0, 0.0, 0.0), (0.006, 0.0, 0.0), (-0.006, 0.0, 0.0), (0.0, 0.006, 0.0), (0.0, -0.006, 0.0))
SIZES = (0.02, 0.03, 0.04, 0.05, 0.06)  # m, seed 004 Sec. V
FORWARD_MODEL_SIZE = 0.035  # m, seed 004 Sec. III


def check_task(task: str) -> Task:
    if task not in TASKS:
        raise ConfigurationError(f"unknown seed-004 task {task!r}; known: {', '.join(TASKS)}")
    return "roll" if task == "roll" else "pull"


def task_postures(task: str, size: float) -> RegraspPostures:
    """Pre-grasp, start and goal motor postures (13,) rad for a sphere of ``size`` m."""
    roll = regrasp_postures("sphere", size)
    if check_task(task) == "roll":
        return roll
    goal = roll.start.copy()
    goal[t1.MOTOR_NAMES.index("index_pip")] += PULL_PIP
    goal[t1.MOTOR_NAMES.index("thumb_mp")] += PULL_THUMB
    goal[t1.MOTOR_NAMES.index("thumb_ip")] += PULL_THUMB
    return dataclasses.replace(roll, goal=np.minimum(goal, t1.twendy_one_spec().upper))


def held(world: TwendyWorld) -> bool:
    return not world.is_dropped() and world.touches("index") and world.touches("thumb")


def succeeded(task: str, world: TwendyWorld, object_start: np.ndarray) -> bool:
    """The final grasp judged by ground truth: held, and the roll turned / the pull travelled."""
    if not held(world):
        return False
    if check_task(task) == "roll":
        return fingertip_turn(world) >= MIN_TURN
    return bool(object_start[0] - world.object_position()[0] >= PULL_MIN_TRAVEL)
