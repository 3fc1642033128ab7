"""Seed 004's simple grasp-stability evaluator (Sec. IV): three features against thresholds.

stability = e(m(theta(t+1), h(t+1))): the mechanical model m gives the angle between the two
fingertip forces and each force's magnitude (:func:`handsdk.pull.features.simple_features`); e
calls the grasp unstable when every feature is past its threshold on its unstable side (the
seed: "if all the values of these three features were bigger than their corresponding
threshold, an unstable grasp was predicted"; which side is unstable is fitted per feature here,
as is each threshold: the seed set them by hand). Fitted on training trials so that drops are
flagged at the drop or at most ``EARLY`` steps before, and successful trials never.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from handsdk.pull.features import SIMPLE, simple_features
from handsdk.pull.kinematics import HandKinematics
from handsdk.pull.weights import PullCard, load_arrays, save_arrays

Array = npt.NDArray[np.float64]
EARLY = 4  # steps: seed 004 Sec. IV-A, "in the worst case, four time-steps earlier"


@dataclass(frozen=True)
class ThresholdEvaluator:
    """``thresholds`` (3,) and ``unstable_above`` (3,) bools, for :data:`SIMPLE`'s features;
    unstable where ``every`` feature is past its threshold (the seed's rule) or, ``every=False``,
    where any one is."""

    thresholds: Array
    unstable_above: npt.NDArray[np.bool_]
    every: bool = True

    def unstable_features(self, features: Array) -> npt.NDArray[np.bool_]:
        past = np.where(self.unstable_above, features > self.thresholds, features < self.thresholds)
        return np.asarray(np.all(past, axis=-1) if self.every else np.any(past, axis=-1))

    def stable(self, motors: npt.ArrayLike, touch: npt.ArrayLike, kinematics: HandKinematics | None = None
               ) -> npt.NDArray[np.bool_]:
        """(...,) True where the grasp of the states (..., 7), (..., 14) is called stable."""
        return ~self.unstable_features(simple_features(motors, touch, kinematics))

    def save(self, path: str | Path, card: PullCard) -> tuple[Path, Path]:
        return save_arrays(path, {"thresholds": self.thresholds, "unstable_above": self.unstable_above.astype(np.uint8)},
                           card.model_copy(update={"settings": {**card.settings, "features": list(SIMPLE),
                                                                "every": self.every}}))

    @classmethod
    def load(cls, path: str | Path) -> tuple[ThresholdEvaluator, PullCard]:
        arrays, card = load_arrays(path, "thresholds")
        return cls(arrays["thresholds"].astype(np.float64), arrays["unstable_above"].astype(bool),
                   bool(card.settings.get("every", True))), card


def first_flag(flags: npt.NDArray[np.bool_]) -> int:
    """The first flagged step, or -1."""
    hits = np.flatnonzero(flags)
    return int(hits[0]) if hits.size else -1


def detection_lead(flags: npt.NDArray[np.bool_], drop: int) -> int | None:
    """Steps the first flag comes before the drop (0: at it; negative: late), None: never flagged."""
    first = first_flag(flags)
    return None if first < 0 else drop - first


Starts = npt.NDArray[np.int64]


def _regions(series: Sequence[tuple[Array, int]]) -> tuple[Array, Starts, Array, Starts, npt.NDArray[np.bool_]]:
    """Steps a flag must not touch (before the window; all of a success), steps one must touch
    (the window ending at the drop), each pooled with its series' start (empty segments padded)."""
    early, window, e_start, w_start, success = [], [], [], [], []
    n_early = n_window = 0
    for features, drop in series:
        cut = len(features) if drop < 0 else max(0, min(drop, len(features)) - EARLY)
        e = features[:cut] if cut else np.full((1, 3), np.nan)
        w = features[cut:min(drop, len(features) - 1) + 1] if drop >= 0 else np.full((1, 3), np.nan)
        e_start.append(n_early)
        w_start.append(n_window)
        early.append(e)
        window.append(w if len(w) else np.full((1, 3), np.nan))
        n_early += len(early[-1])
        n_window += len(window[-1])
        success.append(drop < 0)
    return (np.concatenate(early), np.array(e_start, dtype=np.int64), np.concatenate(window),
            np.array(w_start, dtype=np.int64),
            np.array(success))


def fit_thresholds(series: Sequence[tuple[Array, int]], levels: int = 12) -> tuple[ThresholdEvaluator, int]:
    """Grid search over ``levels`` quantile thresholds per feature, both sides of each, and both
    rules (every feature past, as the seed; any one); ``series``: (features (T, 3), drop step or
    -1). Returns the evaluator and how many series it judges right (successes never flagged;
    drops flagged first within ``EARLY`` steps before); the seed's rule wins ties."""
    early, e_start, window, w_start, success = _regions(series)
    pooled = np.concatenate([f for f, _ in series])
    grid = np.quantile(pooled, np.linspace(0.02, 0.98, levels), axis=0)  # (levels, 3)
    best_score, best = -1, ThresholdEvaluator(grid[0], np.zeros(3, dtype=bool))
    for every, sides in itertools.product((True, False), itertools.product((False, True), repeat=3)):
        above = np.array(sides)

        def past(x: Array, k: int, above: npt.NDArray[np.bool_] = above) -> npt.NDArray[np.bool_]:
            v = x[None, :, k]
            t = grid[:, k, None]
            return np.asarray(v > t if above[k] else v < t)  # (levels, P); NaN pads are never past

        def any_flag(x: Array, starts: Starts, every: bool = every) -> npt.NDArray[np.bool_]:
            a, b, c = past(x, 0)[:, None, None], past(x, 1)[None, :, None], past(x, 2)[None, None, :]
            flags = (a & b & c) if every else (a | b | c)
            return np.asarray(np.logical_or.reduceat(flags, starts, axis=-1))

        good = ~any_flag(early, e_start) & (any_flag(window, w_start) | success)
        score = good.sum(axis=-1)
        k = np.unravel_index(int(np.argmax(score)), score.shape)
        if int(score[k]) > best_score:
            best_score = int(score[k])
            best = ThresholdEvaluator(np.array([grid[k[0], 0], grid[k[1], 1], grid[k[2], 2]]), above, every)
    return best, best_score
