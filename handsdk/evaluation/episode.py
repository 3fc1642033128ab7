"""One trial of the seeds' protocol on the MuJoCo rig.

1. The hand opens to the pre-grasp; the stage brings the object to ``offset`` (m, stage frame:
   from the centre between the fingertips, seed 002 Fig. 5) and holds it.
2. The fingers close to the start posture (``close_time``); with ``postures.grasp_force`` they
   press on until each pad reads that force (:func:`press_on`). The stage lets go, the grasp
   settles. If the object is not held then (an offset too far out for the start grasp), the
   trial ends with reason ``"no grasp"`` and the skill never runs; else it starts from the grasp
   as it was reached (``Skill.start_from``).
3. The skill runs closed loop: observe, ``skill.step``, ``hand.command`` (through the safety
   layer), ``rig.tick``, until it is done.
4. The outcome is judged from the simulation's ground truth.

``on_step`` is called at every control step of phase 3 with the observation the skill acted on and
the target that was sent for it (frame k = the observation before action k), so a recorder or a
filmstrip can follow the motion.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

from handsdk.config import seed_rig_config
from handsdk.control.interpolation import interpolate
from handsdk.data.features import REACHED_START
from handsdk.evaluation.outcome import Outcome, judge
from handsdk.hands import allegro
from handsdk.interfaces import JointTarget, Observation
from handsdk.rig import Rig
from handsdk.sim.backends import WORLD_KEY, MujocoStage
from handsdk.sim.config import ObjectConfig
from handsdk.sim.world import World
from handsdk.skills.base import Skill, task_parameter
from handsdk.skills.grip_reflex import light_pads
from handsdk.skills.postures import Postures

StepCallback = Callable[[Observation, JointTarget], object]

# The contact-guarded close: small steps, each given time to press, to at most 0.04 rad. At
# 0.05 N it holds the 40 mm sphere at 48 of the push grid's 49 positions and flexes none within
# +-2.5 mm of the centre (docs/measurements.md item 19).
PRESS_STEP = 0.0025  # rad per step, on index j1 and thumb j2 each
PRESS_SETTLE = 5  # control steps between steps
PRESS_STEPS = 16  # steps at most


def trial_rig_config(seed: int, obj: ObjectConfig, encoder_error: float = 0.0) -> dict[str, Any]:
    """The seeds' MuJoCo rig on which collection, rollouts, evaluation and the ceiling run
    episodes: ``seed`` and ``obj``, and with ``encoder_error`` (rad) joints whose links miss
    their encoders (:class:`~handsdk.sim.config.SensorEffects`). Left out at 0, so that rigs
    and files stay as they were without it."""
    sensors: dict[str, Any] = {"sensors": {"encoder_error": encoder_error}} if encoder_error else {}
    return seed_rig_config(seed=seed, object=obj.model_dump(), **sensors)


def world_of(rig: Rig) -> World:
    try:
        return rig.resources.shared[WORLD_KEY]  # type: ignore[no-any-return]
    except KeyError as err:
        raise TypeError("episodes with ground-truth outcomes need a MuJoCo rig") from err


def press_on(rig: Rig, start: npt.NDArray[np.float64], force: float) -> npt.NDArray[np.float64]:
    """Flex the closing joints of ``start`` (16,) on, each while its pad's taxels read less than
    ``force`` N of normal force in all, commanding each step; returns the start so reached."""
    start = np.array(start, dtype=float)
    for _ in range(PRESS_STEPS):
        light = light_pads(rig.observe(), force)
        if not any(light):
            break
        for joint, flex in zip(allegro.CLOSING_JOINTS, light):
            start[joint] += PRESS_STEP if flex else 0.0
        for _ in range(PRESS_SETTLE):
            rig.hand.command(JointTarget(start))
            rig.tick()
    return start


def grasp(rig: Rig, postures: Postures, offset: npt.ArrayLike, close_time: float = 0.5,
          settle_time: float = 0.3) -> npt.NDArray[np.float64]:
    """Phases 1 and 2: place the object at ``offset`` with the stage and close the fingers on it;
    returns the start posture the fingers hold (``postures.start``, or further with
    ``postures.grasp_force``)."""
    world = world_of(rig)
    stage = rig.stage
    assert isinstance(stage, MujocoStage)
    world.define_stage_frame(postures.start)
    world.reset(postures.pregrasp, object_position=world.stage_to_world(offset), holding=True)
    rig.hand.deactivate()
    rig.hand.activate()  # the first target steps from the measured (pre-grasp) posture
    steps = max(1, round(close_time / rig.period))
    for k in range(steps):
        rig.hand.command(JointTarget(interpolate(postures.pregrasp, postures.start, (k + 1) / steps)))
        rig.tick()
    for _ in range(round(settle_time / rig.period)):
        rig.hand.command(JointTarget(postures.start))
        rig.tick()
    start = postures.start if postures.grasp_force is None else press_on(rig, postures.start, postures.grasp_force)
    stage.release()
    for _ in range(round(settle_time / rig.period)):
        rig.hand.command(JointTarget(start))
        rig.tick()
    return np.array(start, dtype=float)


def run_episode(rig: Rig, skill: Skill, postures: Postures, task: str | float = "twist",
                offset: npt.ArrayLike = (0.0, 0.0, 0.0), max_steps: int | None = None,
                on_step: StepCallback | None = None,
                on_start: Callable[[Observation], None] | None = None) -> Outcome:
    """Run one trial; returns its outcome. The rig must be connected and active.

    ``on_start`` sees the observation the skill is reset with; ``on_step`` each later one. With
    ``postures.grasp_force``, the outcome's ``extra["start"]`` (``REACHED_START``) is the start
    the close reached.
    """
    tau = task_parameter(task)
    start = grasp(rig, postures, offset)
    skill.start_from(start)
    at_start = judge(world_of(rig), postures, tau, np.asarray(offset, dtype=float), 0, skill.name)
    if at_start.dropped:  # nothing to manipulate: the offset is not a grasp
        return dataclasses.replace(at_start, success=False, grasped=False, reason="no grasp")
    obs = rig.observe()
    if on_start is not None:
        on_start(obs)
    skill.reset(obs, tau)
    limit = max_steps or round((postures.duration + 1.0) / rig.period)
    steps = 0
    while not skill.done and steps < limit:
        sent = rig.hand.command(skill.step(obs))
        if on_step is not None:
            on_step(obs, sent)
        rig.tick()
        steps += 1
        obs = rig.observe()
    outcome = judge(world_of(rig), postures, tau, np.asarray(offset, dtype=float), steps, skill.name)
    if postures.grasp_force is not None:  # recorded, so that training corrects the motion the skill ran
        outcome.extra[REACHED_START] = start.tolist()
    return outcome
