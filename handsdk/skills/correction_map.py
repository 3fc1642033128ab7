"""A clone of the adaptive demonstrator that locates the object once: the correction map.

The adaptive demonstrator (:mod:`handsdk.demonstrations.demonstrator`) finds one goal correction per
initial offset. :class:`CorrectionMap` holds them as a function of where the object is (stage
offset and object size; inverse-distance blend of the nearest demonstrations).
:class:`OffsetEstimator` finds offset and size from what a skill
sees when it starts (the settled grasp's taxels, F/T and joints; ridge regression on the
demonstrations' first steps). :class:`CorrectionMapSkill` puts them together: it locates the
object once and runs posture interpolation towards the goal the demonstrations used there. It
is open loop after that first look, unlike the seeds' networks, which see every step.

Saved as ``stem.safetensors`` (arrays) plus ``stem.json`` (a card with format
``handsdk-correction-map/1``) by ``handsdk ceiling --save``; ``handsdk eval --controller stem``
evaluates it. :mod:`handsdk.demonstrations.ceiling` runs the same skill with the true offset, the
bound on any clone of the demonstrations.
"""

from __future__ import annotations

import dataclasses
import json
import logging
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from safetensors.numpy import load_file, save_file

from handsdk.data.episode import Episode, open_episodes
from handsdk.hands import allegro
from handsdk.interfaces import Observation
from handsdk.interfaces.errors import ConfigurationError
from handsdk.skills.base import task_parameter
from handsdk.skills.interpolation import InterpolationSkill
from handsdk.skills.postures import Postures
from handsdk.stems import card_file, stem_of, weights_file

logger = logging.getLogger(__name__)

MAP_FORMAT = "handsdk-correction-map/1"
ACTIVE = np.array(allegro.INDEX + allegro.THUMB)  # the joints the demonstrator corrects
DEFAULT_SIZE = 0.040  # m, ObjectConfig's default, for episodes that do not say
FEATURES_DOC = ("index and thumb taxel forces (24 x 3 each), index and thumb F/T (force N, torque "
                "N*m x 100), index and thumb joints (8), at the first step")
REACH = 0.010  # m: farther than this from every demonstration, the map does not correct (an
# estimate off the data, e.g. of an object much larger than any demonstrated, is not an offset)
SOFTENING = 1e-4  # m added to each distance, so a demonstration at the very offset does not
# take all the weight by division by zero


@dataclass(frozen=True)
class CorrectionMap:
    """The demonstrations' goal corrections as a function of where the object is: its stage
    offset and its size.

    Attributes:
        places: (N, 3) m, stage x, y and object size of each demonstration.
        corrections: (N, 8) rad, its correction of the index/thumb goal joints.
        neighbours: how many of the nearest demonstrations are blended. Distance counts a size
            difference like an offset (1 mm for 1 mm), so where there are demonstrations of the
            object's size the nearest are of that size.
        objects: the demonstrations' objects, ``<shape>_<mm>``.
        task: the demonstrations' task as they name it (``"translate"`` tells seed 001's motion
            from the twist-push axis's midpoint, which share the parameter 0); "" if unknown.
    """

    places: npt.NDArray[np.float64]
    corrections: npt.NDArray[np.float64]
    neighbours: int = 4
    objects: tuple[str, ...] = ()
    reach: float = REACH
    task: str = ""

    def __post_init__(self) -> None:
        if len(self.places) == 0 or self.places.shape != (len(self.corrections), 3):
            raise ConfigurationError("a correction map needs (N, 3) places and (N, 8) corrections, N >= 1")
        if self.neighbours < 1:
            raise ConfigurationError("neighbours must be at least 1")

    @classmethod
    def from_episodes(cls, sources: Sources, task: str, neighbours: int = 4) -> CorrectionMap:
        """The successful adaptive demonstrations of ``task`` among ``sources`` (``handsdk
        collect`` folders, or episodes already open).

        Raises:
            ConfigurationError: none there.
        """
        sources = list(sources)
        places, corrections, objects = [], [], set()
        for ep in episodes_of(sources):
            correction = ep.outcome.get("extra", {}).get("goal_correction")
            if ep.task != task or not ep.outcome.get("success") or correction is None:
                continue
            places.append(place_of(ep.attrs))
            objects.add(object_name(ep.attrs.get("object")))
            corrections.append(np.asarray(correction, dtype=float))
        if not places:
            raise ConfigurationError(f"no successful adaptive demonstrations of {task!r} in "
                                     f"{describe(sources)} (record them with handsdk collect)")
        return cls(np.array(places), np.array(corrections), neighbours, tuple(sorted(objects)), task=task)

    def made_on(self, obj: Any) -> bool:
        """Whether the demonstrations include ``obj`` (an episode's object metadata); a map that
        does not record its objects is taken at its word."""
        return not self.objects or object_name(obj) in self.objects

    def covers(self, place: npt.ArrayLike) -> bool:
        """Whether a demonstration lies within ``reach`` of the place."""
        return bool(self._distances(place).min() <= self.reach)

    def _distances(self, place: npt.ArrayLike) -> npt.NDArray[np.float64]:
        return np.asarray(np.linalg.norm(self.places - np.asarray(place, dtype=float)[:3], axis=1))

    def __call__(self, place: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """(8,) rad: the blended correction at a place ((3,) m: stage x, y, object size); zero
        (plain interpolation) where the map does not reach, rather than an extrapolation."""
        distance = self._distances(place)
        if distance.min() > self.reach:
            return np.zeros(self.corrections.shape[1])
        nearest = np.argsort(distance)[: self.neighbours]
        weights = 1.0 / (distance[nearest] + SOFTENING)
        return np.asarray(weights @ self.corrections[nearest] / weights.sum(), dtype=float)


# Where demonstrations come from: ``handsdk collect`` folders (or files), or episodes already open,
# so a caller building maps and an estimator from the same data reads it once.
Sources = Iterable[str | Path | Episode]


def episodes_of(sources: Sources) -> Iterator[Episode]:
    for source in sources:
        if isinstance(source, Episode):
            yield source
        else:
            yield from open_episodes(source)


def describe(sources: list[str | Path | Episode]) -> str:
    opened = sum(isinstance(s, Episode) for s in sources)
    folders = [str(s) for s in sources if not isinstance(s, Episode)]
    return ", ".join(folders + ([f"{opened} given episodes"] if opened or not folders else []))


def place_of(attrs: Mapping[str, Any]) -> npt.NDArray[np.float64]:
    """(3,) m: stage x, y and object size from an episode's metadata (``Episode.attrs``)."""
    config = attrs.get("object")
    size = float(config["size"]) if isinstance(config, dict) and "size" in config else DEFAULT_SIZE
    return np.array([*np.asarray(attrs["stage_offset"], dtype=float)[:2], size])


def object_name(config: Any) -> str:
    """An episode's object metadata (``{"shape": "sphere", "size": 0.04, ...}``) as ``sphere_40``."""
    if isinstance(config, dict) and "shape" in config and "size" in config:
        return f"{config['shape']}_{round(float(config['size']) * 1000)}"
    return "unknown"


def start_features(index_forces: npt.ArrayLike, thumb_forces: npt.ArrayLike, index_wrench: npt.ArrayLike,
                   thumb_wrench: npt.ArrayLike, joints: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """The estimator's inputs: both pads' taxel forces (24, 3), both F/T wrenches (force N,
    torque N*m scaled by 100 to the forces' size) and the 8 index/thumb joints."""
    scale = np.array([1.0, 1, 1, 100, 100, 100])
    return np.concatenate([np.ravel(index_forces), np.ravel(thumb_forces),
                           np.asarray(index_wrench, dtype=float) * scale,
                           np.asarray(thumb_wrench, dtype=float) * scale,
                           np.asarray(joints, dtype=float)[ACTIVE]])


def observation_features(obs: Observation) -> npt.NDArray[np.float64]:
    w = {f: np.concatenate([obs.wrenches[f].force, obs.wrenches[f].torque]) for f in ("index", "thumb")}
    return start_features(obs.tactile["index"].forces, obs.tactile["thumb"].forces, w["index"], w["thumb"],
                          obs.hand.positions)


def episode_start_features(ep: Episode) -> npt.NDArray[np.float64]:
    """:func:`start_features` of an episode's first step (the observation its skill started on)."""
    w = {f: np.concatenate([ep.at_steps(f"force_torque/{f}", "force")[0],
                            ep.at_steps(f"force_torque/{f}", "torque")[0]]) for f in ("index", "thumb")}
    return start_features(ep.at_steps("tactile/index", "forces")[0], ep.at_steps("tactile/thumb", "forces")[0],
                          w["index"], w["thumb"], ep.at_steps("hand", "positions")[0])


@dataclass(frozen=True)
class OffsetEstimator:
    """Where the object is (stage x, y and its size, m) from the start grasp's sensors: ridge
    regression on standardised :func:`start_features`."""

    mean: npt.NDArray[np.float64]
    scale: npt.NDArray[np.float64]
    weights: npt.NDArray[np.float64]  # (n_features, 3)
    intercept: npt.NDArray[np.float64]  # (3,) m, the mean place (not shrunk by the ridge)

    @classmethod
    def fit(cls, sources: Sources, ridge: float = 0.3) -> OffsetEstimator:
        """On the first steps of the episodes among ``sources`` (folders or open episodes; any
        task).

        Raises:
            ConfigurationError: no episodes there.
        """
        sources = list(sources)
        features, places = [], []
        for ep in episodes_of(sources):
            features.append(episode_start_features(ep))
            places.append(place_of(ep.attrs))
        if not features:
            raise ConfigurationError(f"no episodes in {describe(sources)} to fit an estimator on")
        return cls.from_arrays(np.array(features), np.array(places), ridge)

    @classmethod
    def from_arrays(cls, x: npt.ArrayLike, y: npt.ArrayLike, ridge: float = 0.3) -> OffsetEstimator:
        """Ridge regression of ``y`` (N, k) on standardised ``x`` (N, n_features)."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        mean, scale = x.mean(axis=0), x.std(axis=0) + 1e-9
        z, intercept = (x - mean) / scale, y.mean(axis=0)
        weights = np.linalg.solve(z.T @ z + ridge * np.eye(z.shape[1]), z.T @ (y - intercept))
        return cls(mean, scale, weights, intercept)

    def __call__(self, obs: Observation) -> npt.NDArray[np.float64]:
        return self.predict(observation_features(obs))

    def predict(self, features: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """(3,) m from :func:`start_features` (or (N, 3) from (N, n_features))."""
        z = (np.asarray(features, dtype=float) - self.mean) / self.scale
        return np.asarray(z @ self.weights + self.intercept, dtype=float)


class CorrectionMapSkill(InterpolationSkill):
    """Posture interpolation towards the goal the demonstrations used where the object is,
    located once when the skill starts.

    Args:
        postures: the object's start and nominal goals.
        correction_maps: by task parameter (twist -1, push +1).
        locate: where the object is ((3,) m: stage x, y, size) from the observation the skill
            starts on: an :class:`OffsetEstimator`, or the truth in a measurement.
    """

    name = "correction map"

    def __init__(self, postures: Postures, correction_maps: Mapping[float, CorrectionMap],
                 locate: Callable[[Observation], npt.ArrayLike], period: float = 0.01) -> None:
        super().__init__(postures, period)
        self.nominal = postures
        self.correction_maps = dict(correction_maps)
        self.locate = locate
        self.located: npt.NDArray[np.float64] | None = None

    @classmethod
    def from_file(cls, stem: str | Path, postures: Postures, period: float = 0.01) -> CorrectionMapSkill:
        """A clone saved by :func:`save_correction_maps` (``handsdk ceiling --save``)."""
        maps, estimator, _ = load_correction_maps(stem)
        return cls(postures, maps, estimator, period)

    @classmethod
    def pretrained(cls, postures: Postures | None = None, period: float = 0.01) -> CorrectionMapSkill:
        """The map shipped in the package (:data:`SHIPPED`: twist and push, 40 and 50 mm
        spheres), on ``postures`` (default: the shipped ``sphere_40``)."""
        from handsdk.skills.postures import load_postures

        return cls.from_file(shipped_map(), postures or load_postures("sphere_40"), period)

    def _map(self, tau: float) -> CorrectionMap:
        try:
            return self.correction_maps[tau]
        except KeyError:
            known = ", ".join(f"{t:+g}" for t in sorted(self.correction_maps))
            raise ConfigurationError(
                f"no demonstrations of task parameter {tau:+g}; this map has {known}") from None

    def start_from(self, start: np.ndarray) -> None:
        self.nominal = self.nominal.starting_at(start)
        super().start_from(start)

    def reset(self, obs: Observation, task: str | float | None = None) -> None:
        self.nominal.check_task(task)
        tau = task_parameter(task)
        self.located = np.asarray(self.locate(obs), dtype=float)[:3]
        correction_map = self._map(tau)
        if not correction_map.covers(self.located):
            logger.warning("the object reads as at %s mm (x, y, size), farther than %.0f mm from every "
                           "demonstration: plain interpolation", np.round(self.located * 1e3, 1),
                           correction_map.reach * 1e3)
        goal = self.nominal.goal(tau).copy()
        goal[ACTIVE] += correction_map(self.located)
        self.postures = dataclasses.replace(self.nominal, goals={tau: goal})
        super().reset(obs, task)


# ------------------------------------------------------------------------------ saved clones


def save_correction_maps(stem: str | Path, maps: Mapping[float, CorrectionMap], estimator: OffsetEstimator,
                         source: str = "") -> tuple[Path, Path]:
    """Write ``stem.safetensors`` (arrays only) and ``stem.json`` (the card)."""
    stem = stem_of(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    tensors = {"estimator.mean": estimator.mean, "estimator.scale": estimator.scale,
               "estimator.weights": estimator.weights, "estimator.intercept": estimator.intercept}
    for tau, cmap in maps.items():
        tensors[f"map{tau:+g}.places"] = cmap.places
        tensors[f"map{tau:+g}.corrections"] = cmap.corrections
    weights, card = weights_file(stem), card_file(stem)
    save_file({k: np.ascontiguousarray(v, dtype=np.float64) for k, v in tensors.items()}, str(weights))
    card.write_text(json.dumps({
        "format": MAP_FORMAT,
        "tasks": {f"{tau:+g}": {"demonstrations": len(m.places), "neighbours": m.neighbours,
                                "objects": list(m.objects), "task": m.task} for tau, m in maps.items()},
        "estimator": {"inputs": FEATURES_DOC, "features": int(estimator.mean.size)},
        "source": source,
    }, indent=1))
    return weights, card


def load_correction_maps(stem: str | Path) -> tuple[dict[float, CorrectionMap], OffsetEstimator, dict[str, Any]]:
    """Read what :func:`save_correction_maps` wrote (no code runs: JSON and raw arrays).

    Raises:
        ConfigurationError: missing files, or not a correction-map card.
    """
    stem = stem_of(stem)
    card = read_map_card(stem)
    if card is None:
        raise ConfigurationError(f"{stem}.json is not a {MAP_FORMAT} card")
    try:
        arrays = load_file(str(weights_file(stem)))
        estimator = OffsetEstimator(arrays["estimator.mean"], arrays["estimator.scale"],
                                    arrays["estimator.weights"], arrays["estimator.intercept"])
        maps = {float(t): CorrectionMap(arrays[f"map{t}.places"], arrays[f"map{t}.corrections"],
                                        int(info["neighbours"]), tuple(info.get("objects", ())),
                                        task=str(info.get("task", "")))
                for t, info in card["tasks"].items()}
    except (OSError, KeyError, ValueError) as err:
        raise ConfigurationError(f"cannot load the correction maps {stem}: {err}") from err
    return maps, estimator, card


SHIPPED = "twist_push"  # handsdk/skills/maps/<name>.safetensors + .json


def shipped_map(name: str = SHIPPED) -> Path:
    """The stem of a correction map shipped in the package.

    Raises:
        ConfigurationError: none of that name ships.
    """
    stem = Path(str(resources.files("handsdk.skills").joinpath("maps"))) / name
    if read_map_card(stem) is None:
        raise ConfigurationError(f"no correction map {name!r} ships in handsdk/skills/maps/; build one with "
                                 "handsdk collect, then handsdk ceiling --save")
    return stem


def read_map_card(stem: str | Path) -> dict[str, Any] | None:
    """The card at ``stem.json`` if it is a correction-map card, else None."""
    path = card_file(stem)
    try:
        card = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    return card if isinstance(card, dict) and card.get("format") == MAP_FORMAT else None
