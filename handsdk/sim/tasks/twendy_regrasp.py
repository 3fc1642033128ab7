"""Seed 000's regrasp trial on the simulated TWENDY-ONE: place, grasp, release, run a skill, judge.

The stage places the object (spheres, cylinders, eggs and cubes of 20-60 mm) at an offset from
the start pinch's centre; the hand closes from a pre-grasp to the start posture; the stage lets
go; the skill runs over the Hand interface. Judged by ground truth as seed 000 judges it (Fig. 3,
Sec. V): the object still held by index and thumb, and the fingertips turned from a vertical to
a horizontal line (the line between the pad centres at least ``MIN_TURN`` from vertical).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np
import numpy.typing as npt

from handsdk.hands import twendy_one as t1
from handsdk.interfaces.samples import JointTarget
from handsdk.rig import Rig
from handsdk.sim.config import ObjectConfig
from handsdk.sim.twendy_backends import twendy_rig_config
from handsdk.sim.twendy_postures import Pinch, solve_pinch
from handsdk.sim.twendy_world import TwendySimConfig, TwendyWorld
from handsdk.skills.base import Skill

MIN_TURN = 60.0  # degrees from vertical: "from being on a vertical line to a horizontal line"
SQUEEZE = 0.004  # m the start and goal pinches close past touching
PRE_GRASP_OPEN = 0.25  # rad the index MP1 and thumb CM2 open before the close
_SEARCH_START = np.array([0.2, 1.2, 0.3, 0.0, 0.5, 0.6, 0.0, 0.5, 0.6, 1.5, 0.0, 0.0, 0.0])


@dataclass(frozen=True)
class RegraspPostures:
    """Motor postures (13,) rad and the start pinch's centre (m, world) for one object."""

    pre_grasp: np.ndarray
    start: np.ndarray
    goal: np.ndarray
    centre: np.ndarray


@cache
def regrasp_postures(shape: str, size: float, model: tuple[tuple[str, float], ...] = ()) -> RegraspPostures:
    """Start (index above, thumb below the object) and goal (the object at the index fingertip's
    side, the thumb beside it), solved on the model's kinematics for an object of ``size`` m."""
    world = TwendyWorld(TwendySimConfig.ideal(model=dict(model)))
    centre = (0.085, 0.04, 0.20 + size / 2)
    start, at = solve_pinch(world, Pinch(centre, size, squeeze=SQUEEZE), start=_SEARCH_START, tolerance=0.01)
    goal, _ = solve_pinch(world, Pinch(tuple(at), size, axis=(0.0, -1.0, 0.0), index_angle=np.pi / 2,
                                       squeeze=SQUEEZE), start=start, tolerance=0.01)
    pre = start.copy()
    pre[t1.MOTOR_NAMES.index("index_mp1")] -= PRE_GRASP_OPEN
    pre[t1.MOTOR_NAMES.index("thumb_cm2")] -= PRE_GRASP_OPEN
    return RegraspPostures(pre, start, goal, at)


@dataclass(frozen=True)
class RegraspOutcome:
    success: bool
    held: bool
    turn_start_deg: float
    turn_end_deg: float
    offset: tuple[float, float, float]
    max_spring_rad: float


def fingertip_turn(world: TwendyWorld) -> float:
    """Degrees between vertical and the line from the thumb's pad centre to the index's."""
    d = world.pad_centre("index") - world.pad_centre("thumb")
    return float(np.degrees(np.arctan2(np.hypot(d[0], d[1]), d[2])))


def run_regrasp_trial(rig: Rig, postures: RegraspPostures, offset: npt.ArrayLike,
                      skill: Callable[[RegraspPostures], Skill],
                      on_step: Callable[[Rig, int], None] | None = None) -> RegraspOutcome:
    """One trial on a TWENDY-ONE MuJoCo rig (hand and stage over their interfaces)."""
    world: TwendyWorld = rig.hand.world  # type: ignore[attr-defined]
    off = np.asarray(offset, dtype=float)
    world.define_stage_frame(postures.centre)
    world.reset(postures.pre_grasp, object_position=world.stage_to_world(off))
    rig.hand.deactivate()
    rig.hand.activate()
    for k in range(60):  # close: 0.6 s
        rig.hand.command(JointTarget(postures.pre_grasp + (postures.start - postures.pre_grasp) * min(1.0, k / 40)))
        rig.tick()
    world.release_object()
    for _ in range(30):
        rig.hand.command(JointTarget(postures.start))
        rig.tick()
    turn_start = fingertip_turn(world)
    controller = skill(postures)
    obs = rig.observe()
    controller.reset(obs)
    springs = 0.0
    k = 0
    while not controller.done:
        rig.hand.command(controller.step(obs))
        rig.tick()
        obs = rig.observe()
        springs = max(springs, float(np.max(np.abs(world.spring_displacements()))))
        if on_step is not None:
            on_step(rig, k)
        k += 1
    held = not world.is_dropped() and world.touches("index") and world.touches("thumb")
    turn = fingertip_turn(world)
    return RegraspOutcome(held and turn >= MIN_TURN, held, turn_start, turn, (off[0], off[1], off[2]), springs)


def regrasp_rig(obj: ObjectConfig, seed: int = 0, **sim: Any) -> Rig:
    """A TWENDY-ONE MuJoCo rig (hand, skin, index and thumb F/T, stage) holding ``obj``."""
    return Rig.from_config(twendy_rig_config(seed=seed, object=obj.model_dump(), **sim))


def interpolation(postures: RegraspPostures) -> Skill:
    from handsdk.skills.regrasp_interpolation import RegraspInterpolation

    return RegraspInterpolation(postures.start, postures.goal)
