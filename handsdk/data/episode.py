"""Reading episodes back: finished ones and the readable part of a killed recording.

>>> Episode.open("runs/episode_000000.h5").steps.action.shape   # doctest: +SKIP
(400, 16)

Without handsdk, a finished episode is ``h5py.File(path, "r")``; a partial one (the writer died)
needs ``h5py.File(path, "r", swmr=True)``, because the writer's "open" flag is still set.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import numpy.typing as npt

from handsdk.data.schema import (
    FINISHED_SUFFIX,
    FORMAT,
    PARTIAL_SUFFIX,
    STATUS_COMPLETE,
    layout_from_dict,
    to_json,
)
from handsdk.interfaces.errors import HandsdkError
from handsdk.interfaces.layout import TactileLayout


class EpisodeFormatError(HandsdkError, ValueError):
    """A file is not a readable handsdk episode."""


@dataclass(frozen=True)
class Stream:
    """One device's recorded samples.

    Attributes:
        path: ``"hand"``, ``"tactile/index"`` ...
        time: (N,) s, the samples' own timestamps.
        fields: name -> (N, ...) arrays (``positions``, ``counts`` ...).
        attrs: the group's attributes (role, name, backend, layout JSON, rate_hz).
    """

    path: str
    time: npt.NDArray[np.float64]
    fields: dict[str, npt.NDArray[Any]]
    attrs: dict[str, Any]

    def __len__(self) -> int:
        return int(self.time.shape[0])

    @property
    def rate_hz(self) -> float:
        """Median sample rate (Hz), from the timestamps."""
        dt = np.diff(self.time)
        dt = dt[dt > 0]
        return float(1.0 / np.median(dt)) if dt.size else 0.0

    @property
    def layout(self) -> TactileLayout:
        """The tactile layout the rows follow (tactile streams only)."""
        raw = self.attrs["layout"]
        return layout_from_dict(json.loads(raw) if isinstance(raw, str) else raw)

    def row_at(self, t: float) -> int:
        """Index of the newest sample at or before ``t`` (the first one before any)."""
        return max(0, int(np.searchsorted(self.time, t, side="right")) - 1)


@dataclass(frozen=True)
class Steps:
    """The control steps: observation rows before each action, and the action sent.

    Attributes:
        time: (K,) s, when the observation was taken.
        action: (K, n_joints) rad, the target that went out after safety (NaN where none was sent).
        has_action: (K,) bool.
        index: stream path -> (K,) row of that stream seen at step k (-1: stream not read).
    """

    time: npt.NDArray[np.float64]
    action: npt.NDArray[np.float64]
    action_time: npt.NDArray[np.float64]
    has_action: npt.NDArray[np.bool_]
    index: dict[str, npt.NDArray[np.int64]]

    def __len__(self) -> int:
        return int(self.time.shape[0])


@dataclass(frozen=True)
class Episode:
    """One recorded trial, loaded into memory.

    Attributes:
        path: the file.
        attrs: root metadata; JSON-valued keys (``rig_config``, ``object``, ``outcome`` ...) decoded.
        streams: by path.
        steps: the control steps.
        is_partial: the recording did not finish (read up to its last flush).
    """

    path: Path
    attrs: dict[str, Any]
    streams: dict[str, Stream]
    steps: Steps
    is_partial: bool = False
    _cache: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    @classmethod
    def open(cls, path: str | Path) -> Episode:
        """Load an episode file (finished or partial).

        Raises:
            EpisodeFormatError: not an HDF5 file, or not a handsdk episode.
        """
        path = Path(path)
        try:
            with h5py.File(path, "r", swmr=True, locking=False) as f:
                if f.attrs.get("format") != FORMAT:
                    raise EpisodeFormatError(f"{path} is HDF5 but not a {FORMAT} file")
                attrs = {k: _decode(v) for k, v in f.attrs.items()}
                streams = {p: _read_stream(f[f"streams/{p}"], p) for p in _stream_paths(f)}
                steps = _read_steps(f["steps"], streams)
        except OSError as err:
            raise EpisodeFormatError(f"cannot read episode {path}: {err}") from err
        partial = path.name.endswith(PARTIAL_SUFFIX) or attrs.get("status") != STATUS_COMPLETE
        return cls(path, attrs, streams, steps, partial)

    # -- convenience ------------------------------------------------------------------------
    @property
    def duration(self) -> float:
        """s between the first and last step."""
        return float(self.steps.time[-1] - self.steps.time[0]) if len(self.steps) else 0.0

    @property
    def task(self) -> str:
        return str(self.attrs.get("task", ""))

    @property
    def task_parameter(self) -> float:
        return float(self.attrs.get("task_parameter", 0.0))

    @property
    def postures(self) -> str:
        """The name of the postures the episode's motion was designed with ("" if none)."""
        value = self.attrs.get("postures", "")
        if isinstance(value, str) and value[:1] == '"':
            value = json.loads(value)  # written JSON-encoded by the recorder
        return str(value or "")

    @property
    def outcome(self) -> dict[str, Any]:
        value = self.attrs.get("outcome")
        return value if isinstance(value, dict) else {}

    def stream(self, path: str) -> Stream:
        try:
            return self.streams[path]
        except KeyError as err:
            raise KeyError(f"episode {self.path.name} has no stream {path!r}; has {sorted(self.streams)}") from err

    def at_steps(self, path: str, name: str) -> npt.NDArray[Any]:
        """(K, ...) field ``name`` of stream ``path`` as seen at each step."""
        key = f"{path}:{name}"
        if key not in self._cache:
            rows = self.steps.index[path]
            self._cache[key] = self.stream(path).fields[name][np.clip(rows, 0, None)]
        return self._cache[key]  # type: ignore[no-any-return]


def episode_paths(root: str | Path, include_partial: bool = True) -> list[Path]:
    """Episode files under a folder and its sub-folders (``handsdk collect`` writes one per
    task), or the file itself, in path order."""
    root = Path(root)
    if root.is_file():
        return [root]
    paths = [p for p in root.rglob(f"*{FINISHED_SUFFIX}") if not p.name.endswith(PARTIAL_SUFFIX)]
    if include_partial:
        paths += list(root.rglob(f"*{PARTIAL_SUFFIX}"))
    return sorted(paths)


def open_episodes(root: str | Path, include_partial: bool = False) -> Iterator[Episode]:
    for path in episode_paths(root, include_partial):
        yield Episode.open(path)


def read_metadata(path: str | Path) -> dict[str, Any]:
    """An episode file's root metadata, JSON-valued keys decoded, without reading its streams."""
    with h5py.File(path, "r", locking=False) as f:
        return {k: _decode(v) for k, v in f.attrs.items()}


def update_metadata(path: str | Path, **values: Any) -> None:
    """Rewrite root metadata of a finished episode file in place (``outcome`` and other
    JSON-valued keys as their JSON), e.g. a rollout given another expert's label."""
    with h5py.File(path, "r+", locking=False) as f:
        for key, value in values.items():
            f.attrs[key] = to_json(value) if isinstance(value, (dict, list)) else value


def _decode(value: Any) -> Any:
    if isinstance(value, bytes):
        value = value.decode()
    if isinstance(value, str) and value[:1] in "{[":
        try:
            return json.loads(value)
        except json.JSONDecodeError:
            return value
    if isinstance(value, np.generic):
        return value.item()
    return value


def _stream_paths(f: h5py.File) -> list[str]:
    paths: list[str] = []

    def visit(name: str, obj: Any) -> None:
        if isinstance(obj, h5py.Group) and "time" in obj:
            paths.append(name)

    f["streams"].visititems(visit)
    return sorted(paths)


def _read_stream(group: h5py.Group, path: str) -> Stream:
    n = group["time"].shape[0]
    fields = {k: group[k][:n] for k in group if k != "time" and isinstance(group[k], h5py.Dataset)}
    # A killed writer may leave fields of different lengths: keep the rows every field has; a
    # write that failed mid-flush may leave a tail of unwritten (zero) rows: timestamps that go
    # back mark where it starts.
    n = min([n, *(v.shape[0] for v in fields.values())])
    n = _valid_prefix(group["time"][:n])
    return Stream(
        path, group["time"][:n], {k: v[:n] for k, v in fields.items()}, {k: _decode(v) for k, v in group.attrs.items()}
    )


def _valid_prefix(times: npt.NDArray[np.float64]) -> int:
    """Rows before the first timestamp that goes back (all of them normally)."""
    back = np.nonzero(np.diff(times) < 0)[0]
    return int(back[0]) + 1 if back.size else int(times.shape[0])


def _read_steps(group: h5py.Group, streams: dict[str, Stream]) -> Steps:
    index = {p: group[f"index/{p}"][:] for p in streams if f"index/{p}" in group}
    lengths = [group[k].shape[0] for k in ("time", "action", "action_time", "has_action")]
    lengths += [v.shape[0] for v in index.values()]
    n = _valid_prefix(group["time"][: min(lengths)])
    # Keep only steps whose rows are on disk (streams are flushed before steps, so normally all).
    for p, rows in index.items():
        bad = np.nonzero(rows[:n] >= len(streams[p]))[0]
        if bad.size:
            n = int(bad[0])
    return Steps(
        time=group["time"][:n],
        action=group["action"][:n],
        action_time=group["action_time"][:n],
        has_action=group["has_action"][:n],
        index={p: rows[:n] for p, rows in index.items()},
    )
