"""Reading episodes back: finished ones and the readable part of a killed recording.

>>> Episode.open("runs/episode_000000.h5").steps.action.shape   # doctest: +SKIP
(400, 16)

A damaged file gives one typed error, quickly (:mod:`handsdk.data.integrity` says how):
:class:`EpisodeFormatError` for a file that is not an episode, :class:`EpisodeCorruptError` for
one cut short or failing a checksum. A killed recording opens, and says so (:attr:`Episode.state`:
"incomplete: the writer died, 450 steps (4.49 s) recovered").

Without handsdk, a finished episode is ``h5py.File(path, "r")``; a partial one (the writer died)
needs ``h5py.File(path, "r", swmr=True)``, because the writer's "open" flag is still set.
"""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import numpy.typing as npt

from handsdk.data.errors import EpisodeCorruptError, EpisodeEmptyError, EpisodeFormatError
from handsdk.data.integrity import (
    DIGEST_ATTR,
    FileProbe,
    metadata_digest,
    open_hdf5,
    probe,
    writer_is_alive,
)
from handsdk.data.schema import (
    FINISHED_SUFFIX,
    FORMAT,
    PARTIAL_SUFFIX,
    STATUS_ABORTED,
    STATUS_COMPLETE,
    STATUS_RECORDING,
    layout_from_dict,
    to_json,
)
from handsdk.interfaces.layout import TactileLayout

__all__ = [
    "Episode",
    "EpisodeCorruptError",
    "EpisodeEmptyError",
    "EpisodeFormatError",
    "Steps",
    "Stream",
    "episode_paths",
    "open_episodes",
    "read_metadata",
    "update_metadata",
]

LIVE_READ_ATTEMPTS = 5  # reads of a file that fails while it changes (a writer mid-flush)
LIVE_READ_PAUSE_S = 0.05

# What h5py, numpy and json raise on a damaged file (after the checks that name the damage)
_READ_ERRORS = (OSError, KeyError, ValueError, TypeError, IndexError, AttributeError, RuntimeError,
                ArithmeticError, MemoryError)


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
        writer_alive: for an unfinished recording, whether its writer still runs (None: unknown,
            e.g. written on another host; also None for a finished episode).
    """

    path: Path
    attrs: dict[str, Any]
    streams: dict[str, Stream]
    steps: Steps
    is_partial: bool = False
    writer_alive: bool | None = None
    _cache: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    @classmethod
    def open(cls, path: str | Path) -> Episode:
        """Load an episode file (finished or partial), checking it.

        Raises:
            EpisodeFormatError: not an HDF5 file, or not a handsdk episode.
            EpisodeCorruptError: damaged (cut short, a checksum failed, parts unreadable).
        """
        path = Path(path)
        attempts = 1
        while True:
            before = _signature(path)
            found = probe(path)
            try:
                return cls._read(path, found)
            except EpisodeCorruptError:
                # a file being written may be caught mid-flush: read it again, unless it is still
                if not found.open_for_write or attempts == LIVE_READ_ATTEMPTS:
                    raise
                time.sleep(LIVE_READ_PAUSE_S)
                if _signature(path) == before:
                    raise
                attempts += 1

    @classmethod
    def _read(cls, path: Path, found: FileProbe) -> Episode:
        left_open = found.open_for_write
        try:
            with open_hdf5(path, swmr=left_open) as f:
                if f.attrs.get("format") != FORMAT:
                    raise EpisodeFormatError(f"{path} is HDF5 but not a {FORMAT} file")
                attrs = {k: _decode(v) for k, v in f.attrs.items()}
                finished = not left_open and attrs.get("status") in (STATUS_COMPLETE, STATUS_ABORTED)
                _check_digest(f, attrs, finished)
                streams = {p: _read_stream(f[f"streams/{p}"], p, finished) for p in _stream_paths(f)}
                steps = _read_steps(f["steps"], streams, finished)
        except EpisodeFormatError as err:
            if not isinstance(err, EpisodeCorruptError) and not found.is_cut_short:
                raise
            raise _damaged(path, found, str(err)) from err
        except _READ_ERRORS as err:
            raise _damaged(path, found, _first_line(err)) from err
        if finished and "n_steps" in attrs and int(attrs["n_steps"]) != len(steps):
            raise EpisodeCorruptError(
                f"episode {path} is damaged: {len(steps)} readable steps of the {attrs['n_steps']} recorded"
            )
        partial = path.name.endswith(PARTIAL_SUFFIX) or not finished or attrs["status"] != STATUS_COMPLETE
        alive = writer_is_alive(attrs) if attrs.get("status") == STATUS_RECORDING else None
        return cls(path, attrs, streams, steps, partial, alive)

    @property
    def status(self) -> str:
        """``complete``, ``aborted`` or ``recording`` (as the file says; see :attr:`state`)."""
        return str(self.attrs.get("status", ""))

    @property
    def state(self) -> str:
        """One line on how the recording ended and what was read of it."""
        got = f"{len(self.steps)} steps ({self.duration:.2f} s)" if len(self.steps) else "0 steps (empty)"
        if self.status == STATUS_COMPLETE:
            return f"complete, {got}"
        if self.status == STATUS_ABORTED:
            return f"aborted ({self.attrs.get('error', 'no reason stored')}), {got} kept"
        if self.writer_alive:
            return f"still recording (writer pid {self.attrs.get('writer_pid')}), {got} so far"
        if self.writer_alive is False:
            return f"incomplete: the writer died, {got} recovered"
        return f"incomplete: never finished (written on {self.attrs.get('writer_host', 'an unknown host')}), {got} read"

    def require_steps(self, purpose: str = "read") -> Episode:
        """This episode, if it has at least one step.

        Raises:
            EpisodeEmptyError: it has none.
        """
        if len(self.steps) == 0:
            raise EpisodeEmptyError(f"episode {self.path} has no steps ({self.state}): nothing to {purpose}")
        return self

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
    """An episode file's root metadata, JSON-valued keys decoded, without reading its streams.

    Raises:
        EpisodeFormatError: not an HDF5 file. EpisodeCorruptError: damaged.
    """
    path = Path(path)
    left_open = probe(path).open_for_write
    try:
        with open_hdf5(path, swmr=left_open) as f:
            return {k: _decode(v) for k, v in f.attrs.items()}
    except _READ_ERRORS as err:
        raise EpisodeCorruptError(f"episode {path} is damaged: {_first_line(err)}") from err


def update_metadata(path: str | Path, **values: Any) -> None:
    """Rewrite root metadata of a finished episode file in place (``outcome`` and other
    JSON-valued keys as their JSON), e.g. a rollout given another expert's label; the metadata
    digest is renewed."""
    with h5py.File(path, "r+", locking=False) as f:
        for key, value in values.items():
            f.attrs[key] = to_json(value) if isinstance(value, (dict, list)) else value
        if DIGEST_ATTR in f.attrs:
            f.attrs[DIGEST_ATTR] = metadata_digest(f, with_shapes=True)


def _signature(path: Path) -> tuple[int, int] | None:
    """Size and modification time: whether a file changed between two reads."""
    try:
        stat = path.stat()
    except OSError:
        return None
    return stat.st_size, stat.st_mtime_ns


def _damaged(path: Path, found: FileProbe, reason: str) -> EpisodeCorruptError:
    cut = f"{found.cut_short_note}: " if found.is_cut_short else ""
    return EpisodeCorruptError(f"episode {path} is damaged: {cut}{reason}; copy it again from its source")


def _first_line(err: BaseException) -> str:
    text = str(err).strip().splitlines()
    return f"{type(err).__name__}: {text[0] if text else ''}"


def _check_digest(f: h5py.File, attrs: dict[str, Any], finished: bool) -> None:
    """Compare the writer's metadata digest (format 2 on) with the file's metadata now."""
    stored = attrs.get(DIGEST_ATTR)
    if stored is None:
        if attrs.get("format_version", 1) != 1:
            raise EpisodeCorruptError(f"its metadata digest ({DIGEST_ATTR}) is missing")
        return
    if stored != metadata_digest(f, with_shapes=finished):
        raise EpisodeCorruptError("its metadata (attributes, datasets) fail their digest")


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


def _read_stream(group: h5py.Group, path: str, finished: bool) -> Stream:
    n = group["time"].shape[0]
    fields = {k: group[k][:n] for k in group if k != "time" and isinstance(group[k], h5py.Dataset)}
    # A killed writer may leave fields of different lengths: keep the rows every field has; a
    # write that failed mid-flush may leave a tail of unwritten (zero) rows: timestamps that go
    # back mark where it starts. A finished episode has neither.
    whole = min([n, *(v.shape[0] for v in fields.values())])
    valid = _valid_prefix(group["time"][:whole])
    if finished and valid != n:
        raise EpisodeCorruptError(f"stream {path} has {valid} whole rows of its {n}")
    return Stream(
        path, group["time"][:valid], {k: v[:valid] for k, v in fields.items()},
        {k: _decode(v) for k, v in group.attrs.items()},
    )


def _valid_prefix(times: npt.NDArray[np.float64]) -> int:
    """Rows before the first timestamp that goes back (all of them normally)."""
    back = np.nonzero(np.diff(times) < 0)[0]
    return int(back[0]) + 1 if back.size else int(times.shape[0])


def _read_steps(group: h5py.Group, streams: dict[str, Stream], finished: bool) -> Steps:
    index = {p: group[f"index/{p}"][:] for p in streams if f"index/{p}" in group}
    lengths = [group[k].shape[0] for k in ("time", "action", "action_time", "has_action")]
    lengths += [v.shape[0] for v in index.values()]
    n = _valid_prefix(group["time"][: min(lengths)])
    # Keep only steps whose rows are on disk (streams are flushed before steps, so normally all).
    for p, rows in index.items():
        bad = np.nonzero((rows[:n] >= len(streams[p])) | (rows[:n] < -1))[0]
        if bad.size:
            n = int(bad[0])
    if finished and n != max(lengths):
        raise EpisodeCorruptError(f"{n} whole steps of the {max(lengths)} stored")
    return Steps(
        time=group["time"][:n],
        action=group["action"][:n],
        action_time=group["action_time"][:n],
        has_action=group["has_action"][:n],
        index={p: rows[:n] for p, rows in index.items()},
    )
