"""Torch datasets over recorded episodes, in the tensor contract of ``handsdk.models``.

A per-step sample (seeds 000, 001) is a dict of float32 tensors normalised to [-1, 1]:
``joints`` (8,), ``wrench`` (12,), ``tactile`` (2, 3, 6, 5) (index then thumb, channels x y z
on the layout grid, zeros where no taxel sits), ``task`` (1,), and the same keys prefixed
``next_`` for the following step. A sequence (seed 002) has the same keys with a leading time
dimension ``(T, ...)``, plus ``mask`` (T,) (1 real, 0 padding) and ``trial`` () int64::

    train = TransitionDataset(train_paths, preprocessing=Preprocessing(min_joint_distance=0.008))
    val = TransitionDataset(val_paths, normalizer=train.normalizer)     # same statistics
    card["normalisation"] = train.normalizer.to_dict()                  # ships with the model

Everything is computed once, at construction, into contiguous tensors, so ``__getitem__`` is
indexing (see ``benchmarks/bench_dataset.py``).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Literal

import numpy as np
import numpy.typing as npt

from handsdk.data.episode import Episode
from handsdk.data.features import StepArrays, step_arrays
from handsdk.data.normalize import Normalizer
from handsdk.data.preprocess import Preprocessing, select_steps
from handsdk.extras import missing_extra
from handsdk.interfaces.errors import ConfigurationError

try:
    import torch
    from torch.utils.data import Dataset
except ModuleNotFoundError as err:
    raise missing_extra("torch", "training datasets") from err

Sample = dict[str, torch.Tensor]
KEYS = ("joints", "wrench", "tactile", "task")


def load_step_arrays(episodes: Sequence[str | Path | Episode]) -> list[StepArrays]:
    """The raw per-step quantities of each episode (trial = position in ``episodes``)."""
    out = []
    for trial, ep in enumerate(episodes):
        episode = ep if isinstance(ep, Episode) else Episode.open(ep)
        out.append(step_arrays(episode.require_steps("learn from"), trial))
    return out


def fit_normalizer(arrays: Sequence[StepArrays], joint_target: str = "measured") -> Normalizer:
    """Min/max over every step of every episode given (fit it on the training split only);
    for a correction ``joint_target``, also of those corrections (normalised under its name)."""
    data = {k: np.concatenate([a.as_dict()[k] for a in arrays]) for k in KEYS}
    if joint_target in CORRECTIONS:
        data[joint_target] = np.concatenate([correction_targets(a, joint_target) for a in arrays])
    return Normalizer.fit(data)


def correction_targets(arrays: StepArrays, joint_target: str) -> npt.NDArray[np.float64]:
    """(K, 8) rad: ``"correction"`` or ``"goal_correction"`` targets of one episode."""
    return arrays.goal_corrections() if joint_target == "goal_correction" else arrays.corrections()


def normalised_tensors(arrays: StepArrays, normalizer: Normalizer) -> dict[str, torch.Tensor]:
    """(K, ...) float32 tensors of one episode, in the contract's shapes."""
    tactile = arrays.layout.to_grid(normalizer.normalise("tactile", arrays.tactile))
    out = {
        "joints": normalizer.normalise("joints", arrays.joints),
        "wrench": normalizer.normalise("wrench", arrays.wrench),
        "tactile": tactile,
        "task": arrays.task,
    }
    return {k: torch.from_numpy(np.ascontiguousarray(v, dtype=np.float32)) for k, v in out.items()}


JointTarget = Literal["measured", "commanded", "correction", "goal_correction"]
JOINT_TARGETS: tuple[JointTarget, ...] = ("measured", "commanded", "correction", "goal_correction")
CORRECTIONS = ("correction", "goal_correction")  # targets relative to posture interpolation


class _EpisodeDataset(Dataset[Sample]):
    """``joint_target``: what ``next_joints`` holds. ``"measured"`` (the seeds): the joints measured
    at the next step. ``"commanded"``: the targets the demonstrator sent at this step, normalised
    like the joints; a controller trained on them outputs commands, squeeze included (under PD
    position control a pinched object holds the measured joints short of the commanded ones, so
    commanding predicted measured joints lets the grip go). ``"correction"``: the commanded
    targets minus posture interpolation's at the same step (``StepArrays.corrections``),
    normalised as ``correction``; a controller trained on them outputs how far to deviate from the
    designed motion, and its skill adds the motion back (not in the seeds: the demonstrators'
    corrections are small beside the motion, and learned as part of it they drown in its error).
    ``"goal_correction"``: the correction of the goal posture that each step's correction implies
    (``StepArrays.goal_corrections``, normalised as ``goal_correction``); its skill interpolates
    towards the corrected goal, so a prediction acts in proportion to the motion's progress and a
    wrong one early in the motion moves the fingers little.

    ``max_steps``: keep only the first steps of each trial, e.g. the motion without the hold
    recorded after it (seed 002's trials are the motion's 400 steps); None keeps all.
    ``cut_lost_grasps``: end each dropped expert-labelled rollout where its grasp was lost
    (:meth:`handsdk.data.features.StepArrays.until_grasp_lost`)."""

    def __init__(self, episodes: Sequence[str | Path | Episode], normalizer: Normalizer | None,
                 joint_target: JointTarget = "measured", max_steps: int | None = None,
                 cut_lost_grasps: bool = False) -> None:
        if max_steps is not None and max_steps < 2:
            raise ConfigurationError(f"max_steps must be at least 2, not {max_steps}")
        arrays = load_step_arrays(episodes)
        if cut_lost_grasps:
            arrays = [a.until_grasp_lost() for a in arrays]
        self.arrays = [a.head(max_steps) for a in arrays]
        if not self.arrays:
            raise ConfigurationError("a dataset needs at least one episode")
        if joint_target not in JOINT_TARGETS:
            raise ConfigurationError(f"joint_target must be one of {JOINT_TARGETS}, not {joint_target!r}")
        relabelled = [Path(a.path).name for a in self.arrays if a.expert_goal is not None]
        if relabelled and joint_target not in CORRECTIONS:
            raise ConfigurationError(
                f"{len(relabelled)} episodes (e.g. {relabelled[0]}) are learner rollouts labelled by an expert:"
                f" what they sent is not a demonstration of {joint_target!r} joints; train them with"
                " joint_target 'correction' or 'goal_correction'")
        self.joint_target = joint_target
        self.normalizer = normalizer if normalizer is not None else fit_normalizer(self.arrays, joint_target)
        self.per_episode = [normalised_tensors(a, self.normalizer) for a in self.arrays]
        self.per_episode_targets = [self._joint_targets(a) for a in self.arrays]

    def _joint_targets(self, arrays: StepArrays) -> torch.Tensor:
        """(K, 8) normalised targets that replace ``next_joints`` (unused for ``"measured"``)."""
        key: str = self.joint_target if self.joint_target in CORRECTIONS else "joints"
        if key == "joints":
            raw = arrays.commands if arrays.commands is not None else arrays.joints
        else:
            raw = correction_targets(arrays, key)
        return torch.from_numpy(np.ascontiguousarray(self.normalizer.normalise(key, raw), dtype=np.float32))

    @property
    def n_episodes(self) -> int:
        return len(self.arrays)


class TransitionDataset(_EpisodeDataset):
    """(state at step k, state at the next step) pairs, preprocessed as the seeds did.

    Args:
        episodes: files or opened episodes; one trial each.
        normalizer: statistics to use (a validation set takes the training set's); None: fit
            min/max on these episodes.
        preprocessing: low-force removal, Euclidean subsampling, random down-sampling.
        pair_with: ``"next_step"``: ``next_`` is the recorded step after k (one control period
            later, seeds 000/001); ``"next_kept"``: the next step kept by preprocessing (seed 004's
            "compared to the last used state").
    """

    def __init__(
        self,
        episodes: Sequence[str | Path | Episode],
        normalizer: Normalizer | None = None,
        preprocessing: Preprocessing | None = None,
        pair_with: Literal["next_step", "next_kept"] = "next_step",
        joint_target: JointTarget = "measured",
        max_steps: int | None = None,
        cut_lost_grasps: bool = False,
    ) -> None:
        super().__init__(episodes, normalizer, joint_target, max_steps, cut_lost_grasps)
        preprocessing = preprocessing or Preprocessing()
        rng = np.random.default_rng(preprocessing.seed)
        current: list[npt.NDArray[np.int64]] = []
        following: list[npt.NDArray[np.int64]] = []
        offset = 0
        for arrays in self.arrays:
            k = len(arrays)
            if pair_with == "next_step":
                kept = select_steps(arrays, np.arange(k - 1), preprocessing, self.normalizer, rng)
                nxt = kept + 1
            else:
                kept_all = select_steps(arrays, np.arange(k), preprocessing, self.normalizer, rng)
                kept, nxt = kept_all[:-1], kept_all[1:]
            current.append(kept + offset)
            following.append(nxt + offset)
            offset += k
        self.steps = torch.from_numpy(np.concatenate(current))
        self.next_steps = torch.from_numpy(np.concatenate(following))
        self.tensors = {key: torch.cat([e[key] for e in self.per_episode]) for key in KEYS}
        self.targets = torch.cat(self.per_episode_targets)
        self.trial = torch.cat([torch.full((len(a),), a.trial, dtype=torch.int64) for a in self.arrays])

    def __len__(self) -> int:
        return int(self.steps.shape[0])

    def __getitem__(self, i: int) -> Sample:
        return {key: value[0] for key, value in self.batch([i]).items()}

    def batch(self, indices: torch.Tensor | Sequence[int]) -> Sample:
        """Many samples at once, stacked (``(B, ...)``): what a training loop should call."""
        idx = torch.as_tensor(indices, dtype=torch.int64)
        k, n = self.steps[idx], self.next_steps[idx]
        out = {key: t[k] for key, t in self.tensors.items()}
        out.update({f"next_{key}": t[n] for key, t in self.tensors.items()})
        if self.joint_target != "measured":
            out["next_joints"] = self.targets[k]
        return out

    def __getitems__(self, indices: Sequence[int]) -> list[Sample]:
        b = self.batch(list(indices))
        return [{key: v[j] for key, v in b.items()} for j in range(len(indices))]


class SequenceDataset(_EpisodeDataset):
    """Whole trials (or windows of them) as padded sequences, for recurrent models (seed 002).

    Args:
        episodes, normalizer: as for :class:`TransitionDataset`.
        length: steps per sequence; None: whole episodes padded to the longest.
        stride: steps between window starts (with ``length``); default ``length``.
        every: keep every n-th step (temporal down-sampling; 1 keeps 100 Hz).
        max_steps, cut_lost_grasps: as for :class:`TransitionDataset`.
    """

    def __init__(
        self,
        episodes: Sequence[str | Path | Episode],
        normalizer: Normalizer | None = None,
        length: int | None = None,
        stride: int | None = None,
        every: int = 1,
        joint_target: JointTarget = "measured",
        max_steps: int | None = None,
        cut_lost_grasps: bool = False,
    ) -> None:
        super().__init__(episodes, normalizer, joint_target, max_steps, cut_lost_grasps)
        if every < 1 or (length is not None and length < 1):
            raise ConfigurationError("length and every must be positive")
        self.sequences = [{k: v[::every] for k, v in e.items()} for e in self.per_episode]
        self.sequence_targets = [c[::every] for c in self.per_episode_targets]
        usable = [int(s["joints"].shape[0]) - 1 for s in self.sequences]  # the last has no next
        self.length = length if length is not None else max(usable)
        step = stride if stride is not None else self.length
        self.windows: list[tuple[int, int]] = []
        for e, n in enumerate(usable):
            starts = [0] if length is None else list(range(0, max(1, n - self.length + 1), step))
            self.windows += [(e, s) for s in starts]

    def __len__(self) -> int:
        return len(self.windows)

    def __getitem__(self, i: int) -> Sample:
        e, start = self.windows[i]
        seq = self.sequences[e]
        n = min(self.length, int(seq["joints"].shape[0]) - 1 - start)
        out: Sample = {}
        for key, t in seq.items():
            out[key] = _padded(t[start:start + n], self.length)
            out[f"next_{key}"] = _padded(t[start + 1:start + 1 + n], self.length)
        if self.joint_target != "measured":
            out["next_joints"] = _padded(self.sequence_targets[e][start:start + n], self.length)
        mask = torch.zeros(self.length)
        mask[:n] = 1.0
        out["mask"] = mask
        out["trial"] = torch.tensor(self.arrays[e].trial, dtype=torch.int64)
        return out


def _padded(t: torch.Tensor, length: int) -> torch.Tensor:
    if t.shape[0] == length:
        return t
    pad = torch.zeros((length - t.shape[0], *t.shape[1:]), dtype=t.dtype)
    return torch.cat([t, pad])
