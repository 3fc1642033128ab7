"""One trial of the seeds' protocol on the MuJoCo rig.

1. The hand opens to the pre-grasp; the stage brings the object to ``offset`` (m, stage frame:
   from the centre between the fingertips, seed 002 Fig. 5) and holds it.
2. The fingers close to the start posture (``close_time``), the stage lets go, the grasp settles.
   If the object is not held then (an offset too far out for the start grasp), the trial ends
   with reason ``"no grasp"`` and the skill never runs.
3. The skill runs closed loop: observe, ``skill.step``, ``hand.command`` (through the safety
   layer), ``rig.tick``, until it is done.
4. The outcome is judged from the simulation's ground truth.

``on_step`` is called at every control step of phase 3 with the observation the skill acted on and
the target that was sent for it (frame k = the observation before action k), so a recorder or a
filmstrip can follow the motion.
"""

from __future__ import annotations

import dataclasses
from typing import Callable

import numpy as np
import numpy.typing as npt

from handsdk.control.interpolation import interpolate
from handsdk.evaluation.outcome import Outcome, judge
from handsdk.interfaces import JointTarget, Observation
from handsdk.rig import Rig
from handsdk.sim.backends import WORLD_KEY, MujocoStage
from handsdk.sim.world import World
from handsdk.skills.base import Skill, task_parameter
from handsdk.skills.postures import Postures

StepCallback = Callable[[Observation, JointTarget], object]


def world_of(rig: Rig) -> World:
    try:
        return rig.resources.shared[WORLD_KEY]  # type: ignore[no-any-return]
    except KeyError as err:
        raise TypeError("episodes with ground-truth outcomes need a MuJoCo rig") from err


def grasp(rig: Rig, postures: Postures, offset: npt.ArrayLike, close_time: float = 0.5,
          settle_time: float = 0.3) -> None:
    """Phases 1 and 2: place the object at ``offset`` with the stage and close the fingers on it."""
    world = world_of(rig)
    stage = rig.stage
    assert isinstance(stage, MujocoStage)
    world.define_stage_frame(postures.start)
    world.reset(postures.pregrasp, object_position=world.stage_to_world(offset), holding=True)
    rig.hand.deactivate()
    rig.hand.activate()  # the first target steps from the measured (pre-grasp) posture
    steps = max(1, int(round(close_time / rig.period)))
    for k in range(steps):
        rig.hand.command(JointTarget(interpolate(postures.pregrasp, postures.start, (k + 1) / steps)))
        rig.tick()
    for _ in range(int(round(settle_time / rig.period))):
        rig.hand.command(JointTarget(postures.start))
        rig.tick()
    stage.release()
    for _ in range(int(round(settle_time / rig.period))):
        rig.hand.command(JointTarget(postures.start))
        rig.tick()


def run_episode(rig: Rig, skill: Skill, postures: Postures, task: str | float = "twist",
                offset: npt.ArrayLike = (0.0, 0.0, 0.0), max_steps: int | None = None,
                on_step: StepCallback | None = None,
                on_start: Callable[[Observation], None] | None = None) -> Outcome:
    """Run one trial; returns its outcome. The rig must be connected and active.

    ``on_start`` sees the observation the skill is reset with; ``on_step`` each later one.
    """
    tau = task_parameter(task)
    grasp(rig, postures, offset)
    at_start = judge(world_of(rig), postures, tau, np.asarray(offset, dtype=float), 0, skill.name)
    if at_start.dropped:  # nothing to manipulate: the offset is not a grasp
        return dataclasses.replace(at_start, success=False, grasped=False, reason="no grasp")
    obs = rig.observe()
    if on_start is not None:
        on_start(obs)
    skill.reset(obs, tau)
    limit = max_steps or int(round((postures.duration + 1.0) / rig.period))
    steps = 0
    while not skill.done and steps < limit:
        sent = rig.hand.command(skill.step(obs))
        if on_step is not None:
            on_step(obs, sent)
        rig.tick()
        steps += 1
        obs = rig.observe()
    return judge(world_of(rig), postures, tau, np.asarray(offset, dtype=float), steps, skill.name)
