"""The centred reference trial's final arrangement, which the full judge compares a trial's with
(:mod:`handsdk.sim.tasks.grasp_judge`).

The reference trial is the one the postures' final contacts come from
(:func:`handsdk.skills.postures.design.measure_final_contacts`): interpolation control from the
centred object, in the same world without encoder error. It is run once per postures, task and
world in a process (about a second) and kept.
"""

from __future__ import annotations

from collections.abc import Callable

from handsdk.config import seed_rig_config
from handsdk.rig import Rig
from handsdk.sim.config import SimConfig
from handsdk.sim.tasks.base import Task, world_of
from handsdk.sim.tasks.grasp_judge import Arrangement, arrangement
from handsdk.sim.tasks.trial import run_trial
from handsdk.skills.interpolation import InterpolationSkill
from handsdk.skills.postures import Postures


def reference_arrangement(postures: Postures, task: float, world: SimConfig,
                          contacts_task: Callable[[], Task]) -> Arrangement | None:
    """The arrangement at the end of the centred interpolation trial of ``task`` on ``postures``
    in ``world`` (its seed and encoder error set aside, and its PD run in the model: a world
    driven by torques from outside, the CAN emulator's, runs the same law); None if that trial
    dropped the object. ``contacts_task`` makes the task the trial runs: the caller's own,
    judged by the contacts alone and measuring no reference of its own."""
    canonical = world.model_copy(update={"seed": 0, "hand_drive": "pd",
                                         "sensors": world.sensors.model_copy(update={"encoder_error": 0.0})})
    key = (postures.to_json(), round(task, 9), canonical.model_dump_json())
    if key not in _MEASURED:
        if len(_MEASURED) >= _KEEP:
            _MEASURED.pop(next(iter(_MEASURED)))
        _MEASURED[key] = _measure(postures, canonical, contacts_task())
    return _MEASURED[key]


_KEEP = 64  # reference trials kept per process
_MEASURED: dict[tuple[str, float, str], Arrangement | None] = {}


def _measure(postures: Postures, world: SimConfig, task: Task) -> Arrangement | None:
    with Rig.from_config(seed_rig_config(**world.model_dump())) as rig:
        outcome = run_trial(rig, InterpolationSkill(postures), postures, task)
        return None if outcome.dropped else arrangement(world_of(rig))
