"""Tasks: what a simulated trial does with the world, apart from the physics (dm_control's
split). A :class:`Task` places the object by the stage's ground truth, says when an episode
ends and judges it from ground truth into an :class:`Outcome` (the seeds' full judge, or the
contacts alone: :mod:`~handsdk.sim.tasks.grasp_judge`); the papers' twist, push and
translate are :class:`PinchTask` s. :func:`run_episode` runs one trial: place, grasp
(:class:`~handsdk.skills.grasp.Grasp`, over the interfaces only), the skill's loop, judge.
Seed 000's regrasp on the simulated TWENDY-ONE is :mod:`~handsdk.sim.tasks.twendy_regrasp`.
"""

from handsdk.sim.tasks.base import Task, world_of
from handsdk.sim.tasks.episode import place_and_grasp, run_episode, trial_rig_config
from handsdk.sim.tasks.grasp_judge import JUDGES, GraspMeasures, JudgeName, Verdict, failure_of, rejudge, verdict
from handsdk.sim.tasks.outcome import ENCODER_ERROR, ENCODER_OFFSETS, Outcome
from handsdk.sim.tasks.pinch import CONTACT_TOLERANCE, DROP_HEIGHT, PinchTask, pad_distance
from handsdk.sim.tasks.trial import StepCallback, run_trial

__all__ = [
    "CONTACT_TOLERANCE", "DROP_HEIGHT", "ENCODER_ERROR", "ENCODER_OFFSETS", "JUDGES", "GraspMeasures", "JudgeName",
    "Outcome", "PinchTask", "StepCallback", "Task", "Verdict", "failure_of", "pad_distance", "place_and_grasp",
    "rejudge", "run_episode", "run_trial", "trial_rig_config", "verdict", "world_of",
]
