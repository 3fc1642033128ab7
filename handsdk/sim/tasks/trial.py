"""One trial on a rig, for any :class:`~handsdk.sim.tasks.base.Task`: the task places the
object, the fingers close on it (:class:`~handsdk.skills.grasp.Grasp`, over the interfaces
only), the skill runs closed loop through the hand's safety layer, and the task judges.

It knows no particular task, so a task may run trials of its own (the pinch task's centred
reference trial) without an import cycle.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from handsdk.data.features import REACHED_START
from handsdk.interfaces import JointTarget, Observation
from handsdk.rig import Rig
from handsdk.sim.tasks.base import Task
from handsdk.sim.tasks.outcome import Outcome
from handsdk.skills.base import Skill
from handsdk.skills.grasp import Grasp
from handsdk.skills.postures import Postures

StepCallback = Callable[[Observation, JointTarget], object]


def run_trial(rig: Rig, skill: Skill, postures: Postures, task: Task,
              offset: npt.ArrayLike = (0.0, 0.0, 0.0), max_steps: int | None = None,
              on_step: StepCallback | None = None,
              on_start: Callable[[Observation], None] | None = None) -> Outcome:
    """Run one trial of ``task`` on ``postures`` from ``offset``; returns its outcome. The rig
    must be connected and active.

    ``on_start`` sees the observation the skill is reset with; ``on_step`` each later one. With
    ``postures.grasp_force``, the outcome's ``extra["start"]`` (``REACHED_START``) is the start
    the close reached.
    """
    offset = np.asarray(offset, dtype=float)
    task.place(rig, offset)
    start = Grasp(postures).run(rig)
    skill.start_from(start)
    at_start = task.judge(rig, offset, 0, skill.name)
    if at_start.dropped:  # nothing to manipulate: the offset is not a grasp
        return dataclasses.replace(at_start, success=False, grasped=False, reason="no grasp")
    obs = rig.observe()
    if on_start is not None:
        on_start(obs)
    skill.reset(obs, task.parameter)
    limit = max_steps or task.step_limit(rig.period)
    steps = 0
    while not skill.done and steps < limit:
        sent = rig.hand.command(skill.step(obs))
        if on_step is not None:
            on_step(obs, sent)
        rig.tick()
        steps += 1
        obs = rig.observe()
    outcome = task.judge(rig, offset, steps, skill.name)
    if postures.grasp_force is not None:  # recorded, so that training corrects the motion the skill ran
        outcome.extra[REACHED_START] = start.tolist()
    return outcome
