"""The centred reference trial's final arrangement, which the full judge compares a trial's with
(:mod:`handsdk.sim.tasks.grasp_judge`).

The reference trial is the one the postures' final contacts come from
(:func:`handsdk.skills.postures.design.measure_final_contacts`): interpolation control from the
centred object, in the same world without encoder error. It is run once per postures, task and
world in a process (about a second) and kept.
"""

from __future__ import annotations

import functools

from handsdk.config import seed_rig_config
from handsdk.sim.config import SimConfig
from handsdk.sim.tasks.grasp_judge import Arrangement, arrangement
from handsdk.skills.postures import Postures


def reference_arrangement(postures: Postures, task: float, world: SimConfig) -> Arrangement | None:
    """The arrangement at the end of the centred interpolation trial of ``task`` on ``postures``
    in ``world`` (its seed and encoder error set aside, and its PD run in the model: a world
    driven by torques from outside, the CAN emulator's, runs the same law); None if that trial
    dropped the object."""
    canonical = world.model_copy(update={"seed": 0, "hand_drive": "pd",
                                         "sensors": world.sensors.model_copy(update={"encoder_error": 0.0})})
    return _measured(postures.to_json(), round(task, 9), canonical.model_dump_json())


@functools.lru_cache(maxsize=64)
def _measured(postures_json: str, task: float, world_json: str) -> Arrangement | None:
    import json

    from handsdk.rig import Rig
    from handsdk.sim.tasks.base import world_of
    from handsdk.sim.tasks.episode import run_episode
    from handsdk.sim.tasks.pinch import PinchTask
    from handsdk.skills.interpolation import InterpolationSkill

    postures = Postures.from_dict(json.loads(postures_json))
    with Rig.from_config(seed_rig_config(**json.loads(world_json))) as rig:
        outcome = run_episode(rig, InterpolationSkill(postures), postures,
                              PinchTask(postures, task, judge="contacts", measure_reference=False))
        return None if outcome.dropped else arrangement(world_of(rig))
