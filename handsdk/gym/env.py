"""The MuJoCo rig and a :class:`~handsdk.sim.tasks.Task` as a Gymnasium environment.

One episode is one trial of the task, as :func:`~handsdk.sim.tasks.run_episode` runs it, with
the agent in the skill's place:

* ``reset``: the task places the object at a random stage offset (uniform in +-``offset_range``
  m in x and y, or ``options={"offset": (x, y, z)}``), the :class:`~handsdk.skills.grasp.Grasp`
  closes the fingers on it and the stage lets go. An offset whose grasp does not hold is drawn
  again. The observation is the rig's (:mod:`handsdk.gym.spaces`).
* ``step(action)``: one control period. The action is a **change of joint target** on the
  hand's active joints (``HandSpec.active_joints``, index and thumb on the Allegro), in
  [-1, 1] per joint, times ``action_scale`` rad (at most ``HandSpec.max_step``); the other
  joints hold the grasp. The new target goes through the hand's safety layer (``Hand.command``:
  joint limits, rate limit) and the next change starts from what it let through. Changes rather
  than absolute targets: every action the space allows is one the safety layer passes whole at
  the control rate, and a zero action holds the grasp.
* reward and ends, from the task's judge (:meth:`Task.judge`, ground truth) after every step:
  the episode **terminates** when the object is dropped (reward -1). Else each step is shaped by
  how far the pads' contacts still are from where the task should leave them: ``-SHAPING *
  mean(min(error, SHAPING_DISTANCE)) / SHAPING_DISTANCE``, between ``-SHAPING`` and 0. At the
  task's step limit (``Task.step_limit``, the trial's length) the episode is **truncated**, and
  the judge's verdict then is the sparse reward: +1 more on success. Success is judged at the
  end only, as the papers judge a trial: a task may pass through its goal's contacts on the way
  (the push starts near them).
* ``info``: the judge's verdict so far (``success``, ``dropped``, ``reason``,
  ``contact_errors`` m, ``offset`` m, ``steps``).

``reset(seed=s)`` makes the episode reproducible: the offset and every sensor effect's draws
come from ``s``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from handsdk.gym.spaces import observation_of, observation_space
from handsdk.interfaces import ConfigurationError, JointTarget
from handsdk.rig import Rig
from handsdk.sim.tasks import PinchTask, Task, trial_rig_config, world_of
from handsdk.sim.tasks.outcome import Outcome
from handsdk.skills.grasp import GRASP_FORCE, Grasp
from handsdk.skills.postures import Postures
from handsdk.skills.postures.cache import ObjectSpec, PostureCache

ACTION_SCALE = 0.01  # rad of target change per unit of action: 1 rad/s at 100 Hz, a fifth of the safety layer's limit
SHAPING = 0.01  # the most a step's shaped reward takes away
SHAPING_DISTANCE = 0.01  # m of contact error at which the shaped reward bottoms out
DROP_REWARD = -1.0
SUCCESS_REWARD = 1.0
GRASP_TRIES = 10  # offsets drawn at a reset before giving up on a grasp that holds
CONTROLLER = "gym"  # what the judge's outcomes call the agent


class HandEnv(gym.Env[dict[str, Any], npt.NDArray[np.float32]]):
    """A task on a MuJoCo rig, an episode per trial.

    Args:
        rig_config: the rig (a MuJoCo rig: the task places and judges by ground truth).
        task: what a trial does with the world.
        postures: the object's pre-grasp and start, for the grasp that starts every trial.
        offset_range: m, half-width of the square the stage offsets are drawn from.
        action_scale: rad of target change per unit of action (default :data:`ACTION_SCALE`).

    Raises:
        ConfigurationError: a rig that is not simulated, a negative ``offset_range``, or an
            ``action_scale`` that is not in (0, ``HandSpec.max_step``].
    """

    metadata = {"render_modes": []}  # noqa: RUF012  (gymnasium's attribute; no rendering yet)

    def __init__(self, rig_config: dict[str, Any], task: Task, postures: Postures, offset_range: float = 0.0025,
                 action_scale: float = ACTION_SCALE) -> None:
        if not offset_range >= 0:
            raise ConfigurationError(f"offset_range must be >= 0 m, got {offset_range}")
        self.task = task
        self.postures = postures
        self.offset_range = float(offset_range)
        self.rig = Rig.from_config(rig_config)
        self.rig.__enter__()  # connects and activates every device (closing them if one fails) until close()
        try:
            self._world = world_of(self.rig)
            spec = self.rig.hand.spec
            if not 0 < action_scale <= spec.max_step:
                raise ConfigurationError(f"action_scale must be in (0, {spec.max_step}] rad (the safety layer's"
                                         f" max_step), got {action_scale}")
        except ConfigurationError:
            self.rig.close()
            raise
        self._active = np.array(spec.active_joints or range(spec.n_joints), dtype=int)
        self._scale = float(action_scale)
        self.observation_space = observation_space(self.rig)
        self.action_space = spaces.Box(-1.0, 1.0, (self._active.size,), dtype=np.float32)
        self._limit = task.step_limit(self.rig.period)
        self._target = np.array(postures.start, dtype=float)
        self._offset = np.zeros(3)
        self._steps = 0

    # -- gymnasium API ----------------------------------------------------------------------
    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[dict[str, Any], dict[str, Any]]:
        super().reset(seed=seed)
        self._world.reseed(int(self.np_random.integers(2**63)))
        fixed = None if options is None or "offset" not in options else np.asarray(options["offset"], dtype=float)
        for _ in range(1 if fixed is not None else GRASP_TRIES):
            offset = fixed if fixed is not None else self._draw_offset()
            self.task.place(self.rig, offset)
            start = Grasp(self.postures).run(self.rig)
            outcome = self.task.judge(self.rig, offset, 0, CONTROLLER)
            if not outcome.dropped:
                break
        else:
            raise ConfigurationError(f"no grasp of {self.postures.name} held at the offsets tried"
                                     f" ({'given' if fixed is not None else f'+-{self.offset_range * 1e3:g} mm'})")
        self._offset, self._target, self._steps = offset, start, 0
        return observation_of(self.rig.observe()), _info(outcome)

    def step(self, action: npt.NDArray[np.float32]) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        change = np.asarray(action, dtype=float)
        if change.shape != self._active.shape or not np.all(np.isfinite(change)):
            raise ConfigurationError(f"action must be {self._active.shape} finite values in [-1, 1], got {action!r}")
        target = self._target.copy()
        target[self._active] += np.clip(change, -1.0, 1.0) * self._scale
        self._target = np.array(self.rig.hand.command(JointTarget(target)).positions)
        self.rig.tick()
        self._steps += 1
        outcome = self.task.judge(self.rig, self._offset, self._steps, CONTROLLER)
        terminated = outcome.dropped
        truncated = not terminated and self._steps >= self._limit
        if terminated:
            reward = DROP_REWARD
        else:
            reward = -SHAPING * float(np.mean(np.minimum(outcome.contact_errors, SHAPING_DISTANCE))) / SHAPING_DISTANCE
            if truncated and outcome.success:
                reward += SUCCESS_REWARD
        return observation_of(self.rig.observe()), reward, terminated, truncated, _info(outcome)

    def close(self) -> None:
        self.rig.close()
        super().close()

    def _draw_offset(self) -> npt.NDArray[np.float64]:
        x, y = self.np_random.uniform(-self.offset_range, self.offset_range, 2)
        return np.array([x, y, 0.0])


def _info(outcome: Outcome) -> dict[str, Any]:
    return {"success": outcome.success, "dropped": outcome.dropped, "reason": outcome.reason,
            "contact_errors": np.array(outcome.contact_errors), "offset": np.array(outcome.offset),
            "steps": outcome.steps}


class PinchEnv(HandEnv):
    """A seeds' pinch task (:class:`~handsdk.sim.tasks.PinchTask`: twist, push, translate, or a
    task parameter in [-1, 1]) on an object, on the seeds' MuJoCo rig.

    Args:
        task: ``"twist"``, ``"push"``, ``"translate"`` or a task parameter.
        object: ``<shape>_<mm>`` (``sphere_40``); its shipped postures, else designed ones.
        seed: the simulation's seed (``SimConfig.seed``); ``reset(seed=...)`` reseeds its draws.
        offset_range, action_scale: as :class:`HandEnv`.
        grasp_force: N each pad is pressed to before the stage lets go (as the evaluations close).
    """

    def __init__(self, task: str | float = "twist", object: str = "sphere_40", seed: int = 0,
                 offset_range: float = 0.0025, action_scale: float = ACTION_SCALE, grasp_force: float | None = None) -> None:
        spec = ObjectSpec.parse(object)
        postures = PostureCache(grasp_force=GRASP_FORCE if grasp_force is None else grasp_force).get(spec, task)
        super().__init__(trial_rig_config(seed, spec.config()), PinchTask(postures, task), postures,
                         offset_range, action_scale)
