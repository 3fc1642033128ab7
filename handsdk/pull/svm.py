"""Seed 004's advanced grasp-stability evaluator (Sec. V): an RBF-kernel SVM on Table I's
features, the features chosen by backward elimination with 5-fold cross-validation.

Samples (Sec. V): every step of a successful trial is stable; of a failed trial, the steps
before the drop whose state (joint angles, F/T, springs, scaled 0..1; not the skin) lies within
``DROP_RADIUS`` of the drop instance's are unstable; all features scaled 0..1. The fitted SVM is
kept as arrays (support vectors, dual coefficients, intercept, gamma, feature scaling), so it is
evaluated and stored without scikit-learn objects or pickles; scikit-learn (the ``learn`` extra)
is needed for fitting only.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from handsdk.interfaces.errors import ConfigurationError
from handsdk.pull.demonstrations import Trial
from handsdk.pull.features import FEATURE_NAMES, grasp_features
from handsdk.pull.kinematics import HandKinematics
from handsdk.pull.weights import PullCard, load_arrays, save_arrays

Array = npt.NDArray[np.float64]
DROP_RADIUS = 0.25  # seed 004 Sec. V
FOLDS = 5  # seed 004 Sec. V


@dataclass(frozen=True)
class Samples:
    features: Array  # (N, 58)
    stable: npt.NDArray[np.bool_]  # (N,)
    size: Array  # (N,) m, the sphere's (for splitting only, never a feature)
    trial: npt.NDArray[np.int64]  # (N,) which trial (cross-validation folds never split one)

    def subset(self, index: npt.ArrayLike) -> Samples:
        i = np.asarray(index)
        return Samples(self.features[i], self.stable[i], self.size[i], self.trial[i])


def trial_samples(trials: Sequence[Trial], kinematics: HandKinematics | None = None) -> Samples:
    """Labelled samples of Sec. V from successful trials and failed trials that dropped the sphere."""
    state_parts = [np.concatenate([t.motors, t.touch], axis=1) for t in trials]
    pooled = np.concatenate(state_parts)
    lo, span = pooled.min(axis=0), np.maximum(np.ptp(pooled, axis=0), 1e-9)
    feats, labels, sizes, ids = [], [], [], []
    for n, (trial, state) in enumerate(zip(trials, state_parts, strict=True)):
        if trial.info.success:
            keep = np.arange(len(state))
        elif trial.info.drop_step > 0:
            scaled = (state - lo) / span
            drop = min(trial.info.drop_step, len(state) - 1)
            near = np.linalg.norm(scaled[:drop] - scaled[drop], axis=1) <= DROP_RADIUS
            keep = np.flatnonzero(near)
        else:
            continue
        if keep.size:
            feats.append(grasp_features(trial.motors[keep], trial.touch[keep], trial.skin[keep], kinematics))
            labels.append(np.full(keep.size, trial.info.success))
            sizes.append(np.full(keep.size, trial.info.size))
            ids.append(np.full(keep.size, n))
    if not feats:
        raise ConfigurationError("no successful or dropped trials to learn stability from")
    return Samples(np.concatenate(feats), np.concatenate(labels), np.concatenate(sizes), np.concatenate(ids))


@dataclass(frozen=True)
class SvmEvaluator:
    """An RBF SVM over the features ``columns`` of :data:`FEATURE_NAMES`, as arrays."""

    columns: npt.NDArray[np.int64]
    lo: Array
    span: Array
    support: Array
    dual: Array
    intercept: float
    gamma: float

    def decision(self, features: Array) -> Array:
        """> 0: stable. ``features`` (N, 58)."""
        x = (np.atleast_2d(features)[:, self.columns] - self.lo) / self.span
        d2 = np.sum(x**2, axis=1)[:, None] + np.sum(self.support**2, axis=1)[None] - 2 * x @ self.support.T
        return np.asarray(np.exp(-self.gamma * np.maximum(d2, 0.0)) @ self.dual + self.intercept)

    def stable_features(self, features: Array) -> npt.NDArray[np.bool_]:
        return np.asarray(self.decision(features) > 0)

    def stable(self, motors: npt.ArrayLike, touch: npt.ArrayLike, skin: npt.ArrayLike | None = None,
               kinematics: HandKinematics | None = None) -> npt.NDArray[np.bool_]:
        m = np.atleast_2d(np.asarray(motors, dtype=float))
        s = np.zeros((len(m), 2)) if skin is None else skin
        return np.asarray(self.decision(grasp_features(m, touch, s, kinematics)) > 0)

    @property
    def feature_names(self) -> list[str]:
        return [FEATURE_NAMES[c] for c in self.columns]

    def save(self, path: str | Path, card: PullCard) -> tuple[Path, Path]:
        arrays = {"columns": self.columns, "lo": self.lo, "span": self.span, "support": self.support,
                  "dual": self.dual, "intercept": np.array([self.intercept]), "gamma": np.array([self.gamma])}
        return save_arrays(path, arrays, card.model_copy(update={"settings": {**card.settings,
                                                                              "features": self.feature_names}}))

    @classmethod
    def load(cls, path: str | Path) -> tuple[SvmEvaluator, PullCard]:
        a, card = load_arrays(path, "svm")
        return cls(a["columns"].astype(np.int64), a["lo"], a["span"], a["support"], a["dual"],
                   float(a["intercept"][0]), float(a["gamma"][0])), card


def _scaling(x: Array) -> tuple[Array, Array]:
    return x.min(axis=0), np.maximum(np.ptp(x, axis=0), 1e-9)


def fit_svm(samples: Samples, columns: Sequence[int], c: float = 10.0) -> SvmEvaluator:
    """An RBF SVC (scikit-learn; gamma 'scale') on ``columns``, kept as arrays."""
    from sklearn.svm import SVC

    cols = np.asarray(columns, dtype=np.int64)
    lo, span = _scaling(samples.features[:, cols])
    x = (samples.features[:, cols] - lo) / span
    svc = SVC(kernel="rbf", C=c, gamma="scale").fit(x, samples.stable)
    sign = 1.0 if bool(svc.classes_[1]) else -1.0  # decision > 0 means classes_[1]
    return SvmEvaluator(cols, lo, span, svc.support_vectors_.astype(np.float64),
                        sign * svc.dual_coef_[0].astype(np.float64), sign * float(svc.intercept_[0]),
                        float(svc._gamma))


def cv_accuracy(x: Array, y: npt.NDArray[np.bool_], groups: npt.NDArray[np.int64], c: float = 10.0,
                folds: int = FOLDS) -> float:
    """Mean 5-fold cross-validated accuracy of an RBF SVC on features 0..1, the folds made of
    whole trials (neighbouring steps of one trial in two folds would score near-copies)."""
    from sklearn.model_selection import GroupKFold, cross_val_score
    from sklearn.svm import SVC

    return float(np.mean(cross_val_score(SVC(kernel="rbf", C=c, gamma="scale"), x, y, groups=groups,
                                         cv=GroupKFold(folds))))


@dataclass(frozen=True)
class Elimination:
    """Backward elimination's path: after each removal, the features left and their CV accuracy."""

    remaining: list[list[int]]
    accuracy: list[float]

    def best_of_size(self, n: int) -> tuple[list[int], float]:
        for cols, acc in zip(self.remaining, self.accuracy, strict=True):
            if len(cols) == n:
                return cols, acc
        raise ConfigurationError(f"the elimination never left {n} features")

    def ranking(self) -> list[int]:
        """Features from the most informative (the last left) to the least (the first removed)."""
        order = [self.remaining[-1][0]] if self.remaining[-1] else []
        for before, after in zip(reversed(self.remaining[:-1]), reversed(self.remaining[1:]), strict=True):
            order += [c for c in before if c not in after]
        return order


def backward_elimination(samples: Samples, start: Sequence[int] | None = None, c: float = 10.0,
                         batch_above: int = 20, batch: int = 3,
                         progress: Callable[[int, float], None] | None = None) -> Elimination:
    """Sec. V's wrapper: leave each feature out in turn, drop the one whose removal keeps the best
    5-fold accuracy, repeat. Above ``batch_above`` features the ``batch`` least informative of a
    round go at once (to fit the machine; below it, one at a time as the seed)."""
    x_all = samples.features
    lo, span = _scaling(x_all)
    x_all = (x_all - lo) / span
    cols = list(range(x_all.shape[1]) if start is None else start)
    y, g = samples.stable, samples.trial
    remaining, accuracy = [list(cols)], [cv_accuracy(x_all[:, cols], y, g, c)]
    while len(cols) > 1:
        scores = [cv_accuracy(x_all[:, [k for k in cols if k != drop]], y, g, c) for drop in cols]
        n_drop = batch if len(cols) > batch_above else 1
        worst = [cols[i] for i in np.argsort(scores)[::-1][:n_drop]]
        cols = [k for k in cols if k not in worst]
        remaining.append(list(cols))
        accuracy.append(cv_accuracy(x_all[:, cols], y, g, c))
        if progress is not None:
            progress(len(cols), accuracy[-1])
    return Elimination(remaining, accuracy)
