"""One trial of the seeds' protocol on the MuJoCo rig.

1. The task places the object: the hand open at the pre-grasp, the stage holding the object at
   ``offset`` (m, stage frame: from the centre between the fingertips, seed 002 Fig. 5).
2. The :class:`~handsdk.skills.grasp.Grasp` skill closes the fingers on it (pressing each pad
   to ``postures.grasp_force`` where set) and the stage lets go. If the object is not held then
   (an offset too far out for the start grasp), the trial ends with reason ``"no grasp"`` and
   the skill never runs; else it starts from the grasp as it was reached (``Skill.start_from``).
3. The skill runs closed loop: observe, ``skill.step``, ``hand.command`` (through the safety
   layer), ``rig.tick``, until it is done or the task's step limit.
4. The task judges the outcome from the simulation's ground truth.

``on_step`` is called at every control step of phase 3 with the observation the skill acted on and
the target that was sent for it (frame k = the observation before action k), so a recorder or a
filmstrip can follow the motion.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

from handsdk.config import seed_rig_config
from handsdk.interfaces import Observation
from handsdk.rig import Rig
from handsdk.sim.config import ObjectConfig
from handsdk.sim.tasks.base import Task
from handsdk.sim.tasks.outcome import Outcome
from handsdk.sim.tasks.pinch import PinchTask
from handsdk.sim.tasks.trial import StepCallback, run_trial
from handsdk.skills.base import Skill
from handsdk.skills.grasp import Grasp
from handsdk.skills.postures import Postures


def trial_rig_config(seed: int, obj: ObjectConfig, encoder_error: float = 0.0) -> dict[str, Any]:
    """The seeds' MuJoCo rig on which collection, rollouts, evaluation and the ceiling run
    episodes: ``seed`` and ``obj``, and with ``encoder_error`` (rad) joints whose links miss
    their encoders (:class:`~handsdk.sim.config.SensorEffects`). Left out at 0, so that rigs
    and files stay as they were without it."""
    sensors: dict[str, Any] = {"sensors": {"encoder_error": encoder_error}} if encoder_error else {}
    return seed_rig_config(seed=seed, object=obj.model_dump(), **sensors)


def place_and_grasp(rig: Rig, postures: Postures, offset: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Phases 1 and 2: the stage places the object at ``offset`` and the fingers close on it;
    returns the start posture they hold."""
    PinchTask(postures).place(rig, offset)
    return Grasp(postures).run(rig)


def run_episode(rig: Rig, skill: Skill, postures: Postures, task: str | float | Task = "twist",
                offset: npt.ArrayLike = (0.0, 0.0, 0.0), max_steps: int | None = None,
                on_step: StepCallback | None = None,
                on_start: Callable[[Observation], None] | None = None) -> Outcome:
    """Run one trial of the :class:`~handsdk.sim.tasks.pinch.PinchTask` ``task`` on
    ``postures`` (or of ``task`` itself, a task made with its own judge): :func:`run_trial`.
    The rig must be connected and active.

    Raises:
        ConfigurationError: ``task`` does not run on ``postures``, or the rig is not simulated.
    """
    chosen = task if isinstance(task, Task) else PinchTask(postures, task)
    return run_trial(rig, skill, postures, chosen, offset, max_steps, on_step, on_start)
