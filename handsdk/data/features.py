"""Per-step training quantities taken from an episode, in raw units (the issue 5/6 contract).

========== ================ ==========================================================
key        raw shape        from
========== ================ ==========================================================
joints     (8,) rad         hand positions, index j0-j3 then thumb j0-j3
wrench     (12,) N, N*m     F/T ``index`` fx fy fz tx ty tz, then ``thumb``
tactile    (2, 24, 3) N     tactile ``index`` then ``thumb`` forces, taxels in layout order
task       (1,)             the episode's task parameter (twist -1, push +1)
========== ================ ==========================================================

Everything is what the controller saw at step k (the observation before action k), plus
``commands`` (8,) rad: the index and thumb targets action k sent (after safety); where a step sent
no action, the measured joints stand in; and ``nominal`` (8,) rad: what posture interpolation
would have commanded at action k (from the postures the episode names), so ``commands - nominal``
is the demonstrator's correction to the designed motion; and ``progress`` (K,): how far the
designed motion is at action k (0 to 1), so ``(commands - nominal) / progress`` is the correction
of the goal that the correction at that step implies.

A learner's rollout labelled by an expert (:mod:`handsdk.demonstrations.dagger`) carries ``expert_goal``
(8,) rad, the goal correction the expert would have used: its corrections are the expert's
(``expert_goal * progress``), not what the learner sent.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from handsdk.data.episode import Episode
from handsdk.hands.allegro import JOINT_NAMES as HAND_JOINTS  # the order postures are stored in
from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.layout import TactileLayout

if TYPE_CHECKING:
    from handsdk.skills.postures import Postures

FINGERTIPS = ("index", "thumb")
EXPERT_LABEL = "expert_goal_correction"  # outcome.extra key of an expert-labelled rollout's label
# outcome.extra key: the (16,) start posture a contact-guarded close flexed on to, past the
# postures' own (Postures.grasp_force); the designed motion an episode corrects starts there
REACHED_START = "start"
# A pad whose taxels' summed normal force is below this has lost the object: a held 40 mm
# sphere reads 0.2-0.35 N per pad through a push, a dropped one 0.04-0.07 N (taxel noise).
GRASP_LOST_N = 0.1
GRASP_LOST_MARGIN = 10  # steps kept after the grasp was lost
JOINT_NAMES = tuple(f"{finger}_{j}" for finger in FINGERTIPS for j in range(4))


@dataclass(frozen=True)
class StepArrays:
    """One episode's per-step quantities, raw units; every array has K rows.

    Attributes:
        joints: (K, 8) rad. wrench: (K, 12). tactile: (K, 2, n_taxels, 3) N. task: (K, 1).
        layout: the tactile layout of both fingertips (for ``to_grid``).
        trial: index of the episode in its dataset. path: its file.
    """

    joints: npt.NDArray[np.float64]
    wrench: npt.NDArray[np.float64]
    tactile: npt.NDArray[np.float64]
    task: npt.NDArray[np.float64]
    layout: TactileLayout
    trial: int
    path: str
    commands: npt.NDArray[np.float64] | None = None
    nominal: npt.NDArray[np.float64] | None = None
    progress: npt.NDArray[np.float64] | None = None
    expert_goal: npt.NDArray[np.float64] | None = None
    dropped: bool = False  # the episode's outcome: the object was dropped

    def __len__(self) -> int:
        return int(self.joints.shape[0])

    def as_dict(self) -> dict[str, npt.NDArray[np.float64]]:
        return {"joints": self.joints, "wrench": self.wrench, "tactile": self.tactile, "task": self.task}

    def head(self, n: int | None) -> StepArrays:
        """The first ``n`` steps (all of them for None)."""
        if n is None or len(self) <= n:
            return self
        return dataclasses.replace(
            self, joints=self.joints[:n], wrench=self.wrench[:n], tactile=self.tactile[:n], task=self.task[:n],
            commands=None if self.commands is None else self.commands[:n],
            nominal=None if self.nominal is None else self.nominal[:n],
            progress=None if self.progress is None else self.progress[:n])

    def until_grasp_lost(self, threshold: float = GRASP_LOST_N, margin: int = GRASP_LOST_MARGIN) -> StepArrays:
        """A dropped expert-labelled rollout up to ``margin`` steps after its grasp was lost (the
        last step at which both pads' taxels still read ``threshold`` N of normal force); other
        episodes whole. After the loss no correction brings the object back, so the expert's
        label there teaches nothing but noise (most of a push dropped in the -x, -y corner)."""
        if not self.dropped or self.expert_goal is None:
            return self
        per_pad = np.abs(self.tactile[..., 2]).sum(axis=-1).min(axis=1)  # (K,) the weaker pad
        held = np.flatnonzero(per_pad >= threshold)
        last = int(held[-1]) if held.size else 0
        return self.head(max(2, last + 1 + margin))

    def corrections(self) -> npt.NDArray[np.float64]:
        """(K, 8) rad: the commands minus posture interpolation's, step by step (for an
        expert-labelled rollout, the expert's: ``expert_goal`` times the motion's progress).

        Raises:
            ConfigurationError: the episode names no postures, or sent no commands.
        """
        if self.commands is None or self.nominal is None or self.progress is None:
            raise ConfigurationError(
                f"episode {Path(self.path).name} has no designed motion to correct (it names no"
                " shipped postures, and no postures/<name>.json lies in its folder or the two above),"
                " so it cannot give correction targets")
        if self.expert_goal is not None:
            return np.asarray(self.progress[:, None] * self.expert_goal[None, :], dtype=np.float64)
        return self.commands - self.nominal

    def goal_corrections(self) -> npt.NDArray[np.float64]:
        """(K, 8) rad: the correction of the goal posture each step's correction implies
        (:meth:`corrections` over the motion's progress). For a demonstrator that interpolates to
        an adapted goal it is that goal's correction at every step, one constant per trial.

        Raises:
            ConfigurationError: as :meth:`corrections`.
        """
        corrections = self.corrections()
        return np.asarray(corrections / np.asarray(self.progress)[:, None], dtype=np.float64)  # set: corrections() checked


def step_arrays(
    episode: Episode,
    trial: int = 0,
    fingertips: Sequence[str] = FINGERTIPS,
    joint_names: Sequence[str] = JOINT_NAMES,
) -> StepArrays:
    """The contract's quantities at every step of ``episode``.

    Raises:
        ConfigurationError: the episode lacks a joint, F/T or tactile stream the contract needs.
    """
    names = list(episode.attrs.get("hand", {}).get("joint_names", []))
    missing = [j for j in joint_names if j not in names]
    if missing:
        raise ConfigurationError(f"episode {episode.path.name} has no joints {missing}")
    cols = [names.index(j) for j in joint_names]
    try:
        joints = episode.at_steps("hand", "positions")[:, cols]
        wrench = np.concatenate(
            [
                np.concatenate([episode.at_steps(f"force_torque/{f}", "force"),
                                episode.at_steps(f"force_torque/{f}", "torque")], axis=1)
                for f in fingertips
            ],
            axis=1,
        )
        tactile = np.stack([episode.at_steps(f"tactile/{f}", "forces") for f in fingertips], axis=1)
        layout = episode.stream(f"tactile/{fingertips[0]}").layout
    except KeyError as err:
        raise ConfigurationError(f"episode {episode.path.name} cannot give training data: {err}") from err
    task = np.full((joints.shape[0], 1), episode.task_parameter)
    steps = episode.steps
    commands = np.array(steps.action[: joints.shape[0], cols], dtype=np.float64)
    sent = np.asarray(steps.has_action[: joints.shape[0]], dtype=bool)
    commands[~sent] = joints[~sent]
    nominal, progress = designed_motion(episode, joints.shape[0], joint_names)
    label = episode.outcome.get("extra", {}).get(EXPERT_LABEL)
    expert_goal = None if label is None else np.asarray(label, dtype=np.float64)
    return StepArrays(joints, wrench, tactile, task, layout, trial, str(episode.path), commands, nominal, progress,
                      expert_goal, dropped=bool(episode.outcome.get("dropped", False)))


POSTURES_FOLDER = "postures"  # where `handsdk collect` and `rollouts` keep designed postures, beside the tasks


def keep_postures(root: Path, postures: Postures) -> None:
    """Save ``postures`` as ``root/postures/<name>.json`` unless they ship in the package: where
    :func:`find_postures` looks for the motion that episodes under ``root/<task>/`` correct."""
    from handsdk.skills.postures import is_shipped

    if not is_shipped(postures.name):
        postures.save(root / POSTURES_FOLDER / f"{postures.name}.json")


def find_postures(episode: Episode) -> Postures | None:
    """The postures an episode names: shipped ones, else ``postures/<name>.json`` in the episode's
    folder or one of the two above it (where ``handsdk collect`` writes those it designed)."""
    from handsdk.skills.postures import load_postures  # postures are data; no skill code runs

    name = episode.postures
    candidates = [name] + [str(folder / POSTURES_FOLDER / f"{name}.json")
                           for folder in list(episode.path.resolve().parents)[:3]]
    for candidate in candidates:
        try:
            return load_postures(candidate)
        except ConfigurationError:
            continue
    return None


def designed_motion(
    episode: Episode, n_steps: int, joint_names: Sequence[str] = JOINT_NAMES,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]] | tuple[None, None]:
    """(K, len(joint_names)) rad: posture interpolation's target at each step of ``episode`` (action k
    is the (k+1)-th control step, as :class:`~handsdk.skills.interpolation.InterpolationSkill`
    counts), from the start its grasp reached (:data:`REACHED_START`), and (K,) its progress
    then (0 to 1); (None, None) when the episode names no postures that load."""
    if not episode.postures or any(j not in HAND_JOINTS for j in joint_names):
        return None, None
    postures = find_postures(episode)
    if postures is None:
        return None, None
    reached = episode.outcome.get("extra", {}).get(REACHED_START)
    if reached is not None:
        postures = postures.starting_at(np.asarray(reached, dtype=float))
    period = float(episode.attrs.get("control_period", 0.01))
    tau = episode.task_parameter
    cols = [HAND_JOINTS.index(j) for j in joint_names]
    elapsed = (np.arange(n_steps) + 1) * period
    rows = [postures.interpolated(tau, t)[cols] for t in elapsed]
    nominal = np.array(rows, dtype=np.float64).reshape(n_steps, len(cols))
    return nominal, np.minimum(1.0, elapsed / postures.duration)


def resultant_force(arrays: StepArrays) -> npt.NDArray[np.float64]:
    """(K,) N: the summed magnitude of the fingertip F/T forces (seed 000's "resultant force")."""
    forces = arrays.wrench.reshape(len(arrays), -1, 6)[:, :, :3]
    return np.asarray(np.linalg.norm(forces, axis=2).sum(axis=1), dtype=np.float64)
