"""The two settings beyond the seeds that the evaluations run with by default (docs/measurements.md,
items 19 and 20). Both read only what the hardware can (the taxels). This module imports nothing,
so that the command line's help reads them without loading the simulation.

- ``GRASP_FORCE``: N each pad is pressed to before the stage lets go, where the postures set no
  force of their own (``Postures.grasp_force``, ``handsdk.evaluation.episode.press_on``); the
  postures alone close to the start as solved. ``handsdk eval``, ``ceiling`` and ``demo`` close
  so; ``handsdk collect`` and ``rollouts``, which record training data, do not (unless asked),
  so that the commands on the shipped network's card record what it was trained on.
- ``GRIP_FLOOR``: N below which either pad's summed normal force makes the grip reflex squeeze
  on (``handsdk.skills.grip_reflex``), under the learned skills whose networks read the taxels.
"""

GRASP_FORCE = 0.05
GRIP_FLOOR = 0.1
