"""Training samples from recorded regrasp demonstrations (seed 000 Sec. IV-A).

Each successful trial is divided into time steps (seed 000: 50 per trial; here one every
``STEP_PERIOD`` s of the recorded motion, about 50 for a 4 s trial). A sample is the sensor
vector at one time step with the trial's size (estimated from the first, settled grasp) and shape
codes, and the target is the next time step's commanded motor angles (the 7 controlled motors).
Preprocessing as the seed: time steps with a low resultant force are removed, time steps that
barely differ from the previous kept one (Euclidean distance in the normalised sensor space) are
cut, then a random down-sampling; all values are normalised to [-1, 1].
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from handsdk.data.episode import Episode, episode_paths
from handsdk.interfaces.errors import ConfigurationError
from handsdk.regrasp.features import MOTORS, resultant_forces, sensor_vector
from handsdk.regrasp.size import GraspSizeEstimator, shape_code, size_code

STEP_PERIOD = 0.08  # s between time steps (seed 000: a trial "divided into 50 time steps")
MIN_FORCE = 0.3  # N, resultant of the two fingertip forces below which a step is "a low resultant force"
MIN_DISTANCE = 0.05  # normalised-space distance below which a step repeats the previous one
KEEP_FRACTION = 0.6  # random down-sampling after the two cuts


@dataclass(frozen=True)
class Samples:
    """Aligned arrays: sensors (N, 93) raw units, size/shape codes (N,), targets (N, 7) rad,
    trial (N,) int: which demonstration each row came from; true size (N,) m; shape names."""

    sensors: np.ndarray
    size: np.ndarray
    shape: np.ndarray
    targets: np.ndarray
    trial: np.ndarray
    true_size: np.ndarray

    def __len__(self) -> int:
        return int(self.sensors.shape[0])

    def take(self, rows: npt.ArrayLike) -> Samples:
        r = np.asarray(rows)
        return Samples(self.sensors[r], self.size[r], self.shape[r], self.targets[r], self.trial[r], self.true_size[r])


def episode_samples(episode: Episode, estimator: GraspSizeEstimator, trial: int) -> Samples:
    """Every time step of one demonstration (no cuts)."""
    steps = episode.steps
    t = steps.time - steps.time[0]
    rows = np.searchsorted(t, np.arange(0.0, t[-1] + 1e-9, STEP_PERIOD))
    rows = rows[rows < len(t)]
    motors = episode.at_steps("hand", "positions")
    springs = episode.at_steps("hand", "spring_displacements")
    wrenches = np.stack([np.concatenate([episode.at_steps(f"force_torque/{f}", "force"),
                                         episode.at_steps(f"force_torque/{f}", "torque")], axis=1)
                         for f in ("index", "thumb")], axis=1)
    skin = episode.at_steps("tactile/skin", "counts")[..., 2]
    vectors = sensor_vector(motors[rows], springs[rows], wrenches[rows], skin[rows])
    actions = steps.action[:, list(MOTORS)]
    targets = actions[np.r_[rows[1:], rows[-1]]]
    vectors, targets = vectors[:-1], targets[:-1]
    size = size_code(estimator.diameter(motors[0], springs[0]))
    meta = episode.attrs
    n = len(vectors)
    return Samples(vectors, np.full(n, size), np.full(n, shape_code(str(meta.get("shape", "")).strip('"'))),
                   targets, np.full(n, trial), np.full(n, float(meta.get("size_m", np.nan))))


def load_demonstrations(root: str | Path | Iterable[Path], successes_only: bool = True,
                        estimator: GraspSizeEstimator | None = None) -> Samples:
    """Every time step of the (successful) demonstrations under ``root``.

    Raises:
        ConfigurationError: no demonstration qualifies.
    """
    paths = episode_paths(root, include_partial=False) if isinstance(root, (str, Path)) else list(root)
    est = estimator or GraspSizeEstimator()
    parts = []
    for k, path in enumerate(paths):
        episode = Episode.open(path)
        if successes_only and not episode.outcome.get("success", False):
            continue
        if len(episode.steps) < 2:
            continue
        parts.append(episode_samples(episode, est, k))
    if not parts:
        raise ConfigurationError(f"no {'successful ' if successes_only else ''}demonstration in {root}")
    return Samples(*(np.concatenate([getattr(p, f) for p in parts]) for f in
                     ("sensors", "size", "shape", "targets", "trial", "true_size")))


@dataclass(frozen=True)
class Scaling:
    """Per-column affine map of raw values onto [-1, 1] (constant columns to 0)."""

    low: np.ndarray
    high: np.ndarray

    @classmethod
    def fit(cls, values: npt.ArrayLike) -> Scaling:
        v = np.asarray(values, dtype=float)
        return cls(v.min(axis=0), v.max(axis=0))

    def apply(self, values: npt.ArrayLike) -> np.ndarray:
        span = np.where(self.high > self.low, self.high - self.low, 1.0)
        scaled = (2.0 * (np.asarray(values, dtype=float) - self.low) / span - 1.0) * (self.high > self.low)
        return np.asarray(scaled, dtype=np.float64)

    def invert(self, scaled: npt.ArrayLike) -> np.ndarray:
        return np.asarray((np.asarray(scaled, dtype=float) + 1.0) / 2.0 * (self.high - self.low) + self.low)


def preprocess(samples: Samples, scaling: Scaling, rng: np.random.Generator,
               min_force: float = MIN_FORCE, min_distance: float = MIN_DISTANCE,
               keep_fraction: float = KEEP_FRACTION) -> Samples:
    """Seed 000's three cuts: low resultant force, redundant (static) steps, random down-sampling."""
    strong = resultant_forces(samples.sensors).sum(axis=1) >= min_force
    scaled = scaling.apply(samples.sensors)
    keep = np.zeros(len(samples), dtype=bool)
    last: np.ndarray | None = None
    for i in range(len(samples)):
        if not strong[i]:
            continue
        if i > 0 and samples.trial[i] != samples.trial[i - 1]:
            last = None
        if last is None or np.linalg.norm(scaled[i] - last) >= min_distance:
            keep[i] = True
            last = scaled[i]
    rows = np.flatnonzero(keep)
    rows = rows[rng.random(rows.size) < keep_fraction]
    return samples.take(np.sort(rows))

