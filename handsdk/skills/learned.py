"""Learned skills: a trained controller closed around the hand's sensors (seeds 001 and 002).

Each :meth:`LearnedSkill.step` feeds what the controller was trained on, in physical units, to a
:class:`~handsdk.models.policy.ControllerPolicy`: the index and thumb joints (rad, from
``obs.hand.positions``), both fingertips' F/T (``obs.wrenches["index"|"thumb"]``), both
fingertips' taxel forces (``obs.tactile["index"|"thumb"].forces``) and the task parameter. The
policy predicts the 8 joint angles one control period ahead; the skill returns them as a full
16-joint :class:`~handsdk.interfaces.samples.JointTarget`, with the middle and ring fingers held
at the park posture, and the hand's safety layer limits what is sent ("the joint angles at the
output are used for control", seed 002 Sec. V-A; seed 001 Sec. IV-B).

- :class:`Twist` and :class:`Push`: the task parameter fixed to -1 and +1 (seed 002 abstract).
  One CNN-LSTM with the task parameter (``seed002-III``) serves both; its shipped weights are
  ``twist_push``.
- :class:`Translate`: seed 001's translating motion on its own postures (``<object>_translate``),
  a separate seed 001 (feed-forward) network; its shipped weights are ``translate``.
- :class:`LearnedSkill`: any controller and any task parameter in [-1, 1] (the seed 002 Table III
  sweep).

A learned skill knows no goal, unless its controller was trained to correct posture interpolation
(``handsdk train --joint-target correction``): then each prediction is added to interpolation's
target at the same step, from ``postures``, so the object's postures must be designed. A
controller trained on ``goal_correction`` predicts the correction of the goal posture, and the
skill interpolates towards the corrected goal (the prediction times the motion's progress).
A ``correction`` controller's targets fade in from interpolation's over the motion's first
``soft_start`` s (:data:`SOFT_START`), so they do not jump at the start, where the demonstrations'
corrections were zero.
Like :class:`~handsdk.skills.interpolation.InterpolationSkill` it
drives the hand for ``duration`` s (by default the postures' duration, the length of the
demonstrated motion: seed 002's trials are its 400 steps) and then holds its last target for
``hold`` s. It is done then, with reason ``GOAL_REACHED``: its motion is complete (it knows no
goal to measure itself against; the task judges where the object ended). ``info.target_spread``
says how far its targets still moved over the last ``hold`` s of the motion.

This module imports only interfaces, hands, control-free models and skills; never sim/.

>>> import numpy as np
>>> from handsdk.models import ControllerPolicy, ModelCard, build
>>> net = build("seed002-III", conv_channels=(2, 2), tactile_fc=(4, 4), hidden=(4, 4), lstm_size=4)
>>> skill = Twist(ControllerPolicy(net, ModelCard.for_model("seed002-III", net)))
>>> skill.name, skill.task
('twist', -1.0)
"""

from __future__ import annotations

import dataclasses
import logging
from collections import deque
from collections.abc import Sequence
from pathlib import Path
from typing import ClassVar

import numpy as np
import numpy.typing as npt

from handsdk.extras import missing_extra
from handsdk.hands import allegro
from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.samples import JointTarget, Observation
from handsdk.models.card import shipped_controllers
from handsdk.models.policy import ControllerPolicy
from handsdk.skills.base import PUSH, TRANSLATE, TWIST, DoneReason, Skill, SkillInfo, task_parameter
from handsdk.skills.grip_reflex import FINGERTIPS, GripReflex  # FINGERTIPS: in the networks' input order
from handsdk.skills.postures import Postures, load_postures, postures_name

try:
    import torch
except ModuleNotFoundError as err:
    raise missing_extra("torch", "the learned skills") from err

logger = logging.getLogger(__name__)

DEFAULT_OBJECT = "sphere_40"  # the postures a skill runs on unless given others

ACTIVE_JOINTS = allegro.INDEX + allegro.THUMB  # the 8 joints the seeds' networks read and predict
# s over which a correction controller's targets fade in from the designed motion. The
# demonstrations' corrections start from zero (the motion starts at the grasp), but a network
# run from a zero LSTM state predicts a few hundredths of a radian at once: enough to drop a
# weak start grasp. Longer fades hold more such grasps and correct the early motion less.
SOFT_START = 0.3


class LearnedSkill(Skill):
    """A trained controller as a closed-loop skill.

    Skills made from one policy share its LSTM state: run one at a time (``reset`` starts over).

    Args:
        policy: the controller with its normalisation (and LSTM state).
        postures: the object's postures; ``start`` is the park posture of the fingers the network
            does not drive, and ``duration`` sets the default length.
        task: the task parameter used when ``reset`` gets none (twist -1, push +1).
        duration: s, how long the controller drives the hand; default ``postures.duration``.
        hold: s, how long the last target is held after that (see the module docstring).
        period: s, control period of the loop calling ``step`` (the training data's: 10 ms).
        park: (16,) rad; default ``postures.start``. Only the joints outside index and thumb are
            used.
        fingertips: names of the tactile arrays and F/T sensors, index first.
        name: what outcomes and logs call the skill (default ``"learned"``).
        keep_squeeze: add the start grasp's PD offset (the park posture's index and thumb targets
            minus the joints measured at ``reset``) to every prediction. The networks predict
            *measured* joints; commanded as targets they lose the few hundredths of a radian by
            which the demonstrations' targets pressed into the object, and with them the grip.
            Not in the seeds; off by default.
        soft_start: s over which the targets fade in from posture interpolation's: at elapsed
            time t the skill commands ``nominal + min(1, t / soft_start) * (predicted - nominal)``.
            Default :data:`SOFT_START` for controllers trained on ``correction`` targets, 0 (off)
            for the others. Not in the seeds.
        grip_reflex: squeezes on under the network's targets while a pad goes light
            (:class:`~handsdk.skills.grip_reflex.GripReflex`); None: off. Not in the seeds.
    """

    name = "learned"

    def __init__(
        self,
        policy: ControllerPolicy,
        postures: Postures | str | None = None,
        *,
        task: str | float | None = None,
        duration: float | None = None,
        hold: float = 0.5,
        period: float = 0.01,
        park: npt.ArrayLike | None = None,
        fingertips: Sequence[str] = FINGERTIPS,
        name: str | None = None,
        keep_squeeze: bool = False,
        soft_start: float | None = None,
        grip_reflex: GripReflex | None = None,
    ) -> None:
        super().__init__()
        self.name = name or type(self).name
        self.policy = policy
        if postures is None:
            postures = postures_name(DEFAULT_OBJECT, task if isinstance(task, str) else "twist")
        self.postures = load_postures(postures) if isinstance(postures, str) else postures
        self.postures.check_task(task)
        self.task = task_parameter(task)
        self.hold = hold
        self.period = period
        self.duration = self.postures.duration if duration is None else float(duration)
        if soft_start is None:  # a goal correction is scaled by the progress: it starts from zero
            soft_start = SOFT_START if policy.predicts_correction and not policy.predicts_goal_correction else 0.0
        self.soft_start = float(soft_start)
        if self.duration <= 0 or period <= 0 or hold < 0 or not self.soft_start >= 0:
            raise ConfigurationError(
                f"{type(self).__name__}: duration {self.duration} s and period {period} s must be > 0,"
                f" hold {hold} s and soft_start {soft_start} s >= 0"
            )
        card_period = policy.card.inputs.control_period_s
        if abs(card_period - period) > 1e-9:
            logger.warning("%s: controller trained at %.3f s per step, run at %.3f s", self.name, card_period, period)
        self.park = np.array(self.postures.start if park is None else park, dtype=float)
        if self.park.shape != (16,):
            raise ConfigurationError(f"park posture has shape {self.park.shape}, expected (16,)")
        self.fingertips = tuple(fingertips)
        self._active = np.array(ACTIVE_JOINTS)
        self.keep_squeeze = keep_squeeze
        self.grip_reflex = grip_reflex
        self._squeeze = np.zeros(len(ACTIVE_JOINTS))
        self._steps = 0
        self._recent: deque[npt.NDArray[np.float64]] = deque(maxlen=round(hold / period) + 1)
        self._last = self.park.copy()
        self._info = SkillInfo(task=self.task)

    @property
    def architecture(self) -> str:
        return self.policy.card.architecture

    def reset(self, obs: Observation, task: str | float | None = None) -> None:
        """Start a new motion: forget the LSTM state and check ``obs`` carries every input.

        Raises:
            ConfigurationError: a fingertip's tactile array or F/T sensor is missing, or its
                taxel layout is not the one the controller was trained on.
        """
        self.postures.check_task(task)
        tau = self._task_for(task)
        self._check_sensors(obs)
        self.policy.reset()
        measured = np.asarray(obs.hand.positions, dtype=float)[self._active]
        self._squeeze = self.park[self._active] - measured if self.keep_squeeze else np.zeros(len(self._active))
        self._steps = 0
        self._recent.clear()
        self._last = self.park.copy()
        if self.grip_reflex is not None:
            self.grip_reflex.reset()
        self._info = SkillInfo(task=tau)

    def start_from(self, start: np.ndarray) -> None:
        self.postures = self.postures.starting_at(start)

    @property
    def total_duration(self) -> float:
        """s, the motion and the hold after it."""
        return self.duration + self.hold

    def _task_for(self, task: str | float | None) -> float:
        return task_parameter(task, default=self.task)

    def step(self, obs: Observation) -> JointTarget:
        """Predict the next index and thumb joints from ``obs`` (the other joints stay parked);
        after ``duration``, hold the last prediction."""
        self._steps += 1
        elapsed = self._steps * self.period
        if elapsed <= self.duration + 1e-9:
            joints, wrench, taxels = self.inputs(obs)
            predicted = self.policy(joints, wrench, taxels, task=self._info.task)
            # the designed motion: what a correction is added to, and where a soft start begins
            nominal = self.postures.interpolated(self._info.task, elapsed)[self._active]
            if self.policy.predicts_correction:
                # Settling is judged on the goal the correction implies: the designed motion moves
                # until its last step, and a correction of the goal grows with it.
                progress = min(1.0, elapsed / self.postures.duration)
                goal_correction = predicted if self.policy.predicts_goal_correction else predicted / progress
                self._recent.append(goal_correction)
                predicted = nominal + goal_correction * progress
            else:
                self._recent.append(predicted)
            if elapsed < self.soft_start:
                predicted = nominal + (elapsed / self.soft_start) * (predicted - nominal)
            self._last = self.park.copy()
            self._last[self._active] = predicted + self._squeeze
        reason, spread = DoneReason.RUNNING, self._info.target_spread
        if elapsed >= self.total_duration - 1e-9:
            reason, spread = DoneReason.GOAL_REACHED, float(np.max(np.ptp(np.stack(self._recent), axis=0)))
        self._info = dataclasses.replace(
            self._info, steps=self._steps, progress=min(1.0, elapsed / self.total_duration), reason=reason,
            target_spread=spread,
        )
        target = self._last.copy() if self.grip_reflex is None else self.grip_reflex(obs, self._last)
        return JointTarget(target, timestamp=obs.time)

    def inputs(
        self, obs: Observation
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """The controller's raw inputs from one observation.

        Returns:
            joints (8,) rad (index j0-j3, thumb j0-j3); wrench (12,) index then thumb
            fx fy fz (N) tx ty tz (N*m) in each sensor's frame; taxels (2, n, 3) N, index then
            thumb, in layout order.
        """
        self._check_sensors(obs)
        joints = np.asarray(obs.hand.positions, dtype=float)[self._active]
        wrench = np.concatenate(
            [np.concatenate([obs.wrenches[f].force, obs.wrenches[f].torque]) for f in self.fingertips]
        )
        taxels = np.stack([np.asarray(obs.tactile[f].forces, dtype=float) for f in self.fingertips])
        return joints, wrench, taxels

    def _check_sensors(self, obs: Observation) -> None:
        missing = [f"tactile {f!r}" for f in self.fingertips if f not in obs.tactile]
        missing += [f"F/T {f!r}" for f in self.fingertips if f not in obs.wrenches]
        if missing:
            raise ConfigurationError(
                f"{self.name} ({self.architecture}) needs {', '.join(missing)} in the observation;"
                f" it has tactile {sorted(obs.tactile)} and F/T {sorted(obs.wrenches)}"
                " (configure the rig with both fingertips' sensors)"
            )
        want = self.policy.card.inputs.tactile_layout
        for f in self.fingertips:
            if obs.tactile[f].layout != want:
                raise ConfigurationError(
                    f"{self.name}: tactile {f!r} has layout {obs.tactile[f].layout!r}, but"
                    f" {self.architecture} was trained on {want!r}"
                )

    @classmethod
    def from_checkpoint(
        cls, path: str | Path, postures: Postures | str | None = None, device: str | torch.device = "cpu",
        **kwargs: object,
    ) -> LearnedSkill:
        """A skill from a saved controller (``out/train/seed002-III`` or either of its files),
        run as ``handsdk eval`` runs it: with a :class:`~handsdk.skills.grip_reflex.GripReflex`
        under a network that reads the taxels (``grip_reflex=None``: without). ``kwargs`` go to
        the skill (``name``, ``soft_start``, ...).

        Raises:
            ConfigurationError: no controller there, or one trained only for other tasks.
        """
        return cls._as_evaluated(ControllerPolicy.from_file(path, device), postures, kwargs)

    @classmethod
    def _as_evaluated(cls, policy: ControllerPolicy, postures: Postures | str | None,
                      kwargs: dict[str, object]) -> LearnedSkill:
        if policy.reads_taxels:
            kwargs.setdefault("grip_reflex", GripReflex())
        return cls(policy, postures, **kwargs)  # type: ignore[arg-type]


class _FixedTaskSkill(LearnedSkill):
    """A learned skill for one named task; its task parameter cannot change."""

    task_name: ClassVar[str]
    task_value: ClassVar[float]
    shipped_name: ClassVar[str]
    architecture_hint: ClassVar[str]

    def __init__(self, policy: ControllerPolicy, postures: Postures | str | None = None, **kwargs: object) -> None:
        if "task" in kwargs:
            raise ConfigurationError(f"{type(self).__name__} fixes its task parameter at {self.task_value}")
        kwargs.setdefault("name", self.task_name)
        if postures is None:
            postures = postures_name(DEFAULT_OBJECT, self.task_name)
        super().__init__(policy, postures, task=self.task_name, **kwargs)  # type: ignore[arg-type]
        card = policy.card
        trained = [t.split()[0] for t in card.data.tasks]
        if "task" not in card.inputs.keys and trained and self.task_name not in trained:
            raise ConfigurationError(
                f"{card.architecture} reads no task parameter and was trained on {trained} only,"
                f" not {self.task_name!r}; train it on {self.task_name} episodes"
            )

    def _task_for(self, task: str | float | None) -> float:
        if task is not None and task_parameter(task) != self.task_value:
            raise ConfigurationError(
                f"{type(self).__name__} runs task {self.task_value} only, not {task!r};"
                " use LearnedSkill for other task parameters"
            )
        return self.task_value

    @classmethod
    def pretrained(
        cls, postures: Postures | str | None = None, device: str | torch.device = "cpu", **kwargs: object
    ) -> LearnedSkill:
        """The controller shipped in the package (``handsdk/models/weights/<shipped_name>.*``),
        with the grip reflex as :meth:`from_checkpoint`.

        Raises:
            ConfigurationError: no weights ship for this skill yet; the message says how to
                train them.
        """
        if cls.shipped_name not in shipped_controllers():
            raise ConfigurationError(
                f"no shipped weights for {cls.__name__} (handsdk/models/weights/{cls.shipped_name}"
                f".safetensors; shipped: {shipped_controllers() or 'none'}). Train them:"
                f" `handsdk collect ...` (see `handsdk collect --help`), then `handsdk train --data"
                f" <episodes> --arch {cls.architecture_hint} --out out/train`, and load them with"
                f" {cls.__name__}.from_checkpoint('out/train/{cls.architecture_hint}')"
            )
        return cls._as_evaluated(ControllerPolicy.pretrained(cls.shipped_name, device), postures, kwargs)


class Twist(_FixedTaskSkill):
    """Roll the object from the top of the index fingertip to its side (seed 002 Fig. 4),
    task parameter -1."""

    task_name = "twist"
    task_value = TWIST
    shipped_name = "twist_push"
    architecture_hint = "seed002-III"


class Push(_FixedTaskSkill):
    """Roll the object from the top of both fingertips to their bottom (seed 002 Fig. 4), task
    parameter +1; the same network as :class:`Twist`."""

    task_name = "push"
    task_value = PUSH
    shipped_name = "twist_push"
    architecture_hint = "seed002-III"


class Translate(_FixedTaskSkill):
    """Seed 001's translating motion (Fig. 5 b-2): the object moved sideways across both pads,
    which keep facing each other as they were (the index from above), the contacts rolling
    around the pads; its own postures (``sphere_40_translate``) and a separate seed 001 network
    (shipped as ``translate``: seed001-V, the MLP on the 3-axis taxels, F/T and joints, after
    thirteen DAgger rounds on spheres, cylinders, an egg and a cube; without the taxels, the
    same recipe loses the untrained 60 mm cylinder and eggs). Seed 001 networks read no task
    parameter; the translate postures' goal sits at 0.
    """

    task_name = "translate"
    task_value = TRANSLATE
    shipped_name = "translate"
    architecture_hint = "seed001-I"
