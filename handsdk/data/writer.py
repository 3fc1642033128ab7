"""Writing one episode file so that a crash loses at most its last second.

The file is HDF5 in single-writer/multiple-reader (SWMR) mode: every dataset is created up front,
rows are buffered in memory and appended once per ``flush_every_s`` (of wall time or of episode
time, whichever comes first), and each flush leaves the file consistent on disk. A flush is
spread over the next few steps (one stream per step, then the steps table and the file flush),
so no single control step pays for all of it. A process killed
with SIGKILL therefore leaves ``episode_NNNNNN.partial.h5`` readable up to its last flush (open it
with ``h5py.File(path, "r", swmr=True)``). A finished episode is closed, its final metadata written,
and renamed to ``episode_NNNNNN.h5`` atomically, so finished episodes are never touched again.

Memory holds at most one flush interval of rows, however long the episode.
This module knows nothing about rigs; :mod:`handsdk.data.recorder` feeds it.
"""

from __future__ import annotations

import errno
import logging
import os
import resource
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import numpy.typing as npt

from handsdk.data.schema import (
    FINISHED_SUFFIX,
    FORMAT,
    FORMAT_VERSION,
    PARTIAL_SUFFIX,
    STATUS_COMPLETE,
    STATUS_RECORDING,
    UNITS,
    Fields,
)
from handsdk.interfaces.errors import HandsdkError

logger = logging.getLogger(__name__)

SPACE_MARGIN = 1 << 20  # bytes kept free beyond a flush's data and new chunks (HDF5 metadata)


class StorageError(HandsdkError, OSError):
    """An episode could not be written (unwritable path, full disk). What was flushed before stays
    readable; the message names the file."""


@dataclass
class StreamLayout:
    """What one stream holds: a prototype array per field (shape and dtype of one row) and the
    attributes of its group (role, name, backend, layout JSON ...)."""

    fields: Fields
    attrs: dict[str, Any] = field(default_factory=dict)


class _Buffer:
    """Rows of one stream waiting for the next flush."""

    def __init__(self, group: h5py.Group, layout: StreamLayout, chunk_rows: int) -> None:
        self.group = group
        self.names = ["time", *layout.fields]
        self.datasets: dict[str, h5py.Dataset] = {}
        protos: dict[str, npt.NDArray[Any]] = {"time": np.zeros((), np.float64), **layout.fields}
        for name, proto in protos.items():
            proto = np.asarray(proto)
            dtype = np.bool_ if proto.dtype == np.bool_ else proto.dtype
            ds = group.create_dataset(
                name, shape=(0, *proto.shape), maxshape=(None, *proto.shape), dtype=dtype,
                chunks=(chunk_rows, *proto.shape),
            )
            ds.attrs["unit"] = UNITS.get(name.split("/")[-1], "")
            self.datasets[name] = ds
        self.shapes = {name: np.shape(proto) for name, proto in protos.items()}
        self.row_bytes = sum(ds.dtype.itemsize * int(np.prod(ds.shape[1:])) for ds in self.datasets.values())
        self.chunk_bytes = chunk_rows * self.row_bytes  # the most a flush allocates anew per dataset
        self.rows: dict[str, list[npt.NDArray[Any]]] = {name: [] for name in self.names}
        self.written = 0
        self.pending = 0

    def append(self, values: Mapping[str, npt.ArrayLike]) -> int:
        for name in self.names:
            row = np.asarray(values[name])
            if row.shape != self.shapes[name]:
                raise ValueError(
                    f"{self.group.name}/{name}: a row of shape {row.shape} in a stream of "
                    f"{self.shapes[name]} (did a device change its shape, e.g. a camera's stream "
                    f"mode, mid-episode? start a new episode instead)"
                )
        for name in self.names:
            self.rows[name].append(np.asarray(values[name]))
        self.pending += 1
        return self.written + self.pending - 1

    def pending_bytes(self) -> int:
        return int(self.pending * self.row_bytes)

    def write(self, count: int | None = None) -> None:
        """Write the oldest ``count`` buffered rows (all by default)."""
        n = self.pending if count is None else min(count, self.pending)
        if n == 0:
            return
        for name in self.names:
            _append_rows(self.datasets[name], self.written, np.stack(self.rows[name][:n]))
            del self.rows[name][:n]
        self.written += n
        self.pending -= n


def _append_rows(ds: h5py.Dataset, start: int, rows: npt.NDArray[Any]) -> None:
    """Grow ``ds`` and write ``rows`` at ``start`` through the low-level API (the high-level
    slice assignment costs several times more per call, and a flush makes ~30 of them)."""
    rows = np.ascontiguousarray(rows, dtype=ds.dtype)
    ds.id.set_extent((start + rows.shape[0], *rows.shape[1:]))
    file_space = ds.id.get_space()
    file_space.select_hyperslab((start,) + (0,) * (rows.ndim - 1), rows.shape)
    ds.id.write(h5py.h5s.create_simple(rows.shape), file_space, rows)


class EpisodeWriter:
    """Append-only writer of one episode.

    Args:
        final_path: where the finished episode goes (``.../episode_000003.h5``); while recording,
            the file is ``.../episode_000003.partial.h5``.
        attrs: root attributes known at the start (rig, task, object ...), JSON-ready scalars or
            strings.
        streams: stream path (``"tactile/index"``) -> its layout.
        action_shape: shape of one action row, e.g. ``(16,)``.
        flush_every_s: longest span (s of wall time, or of episode time) held only in memory.
        wall_clock: seconds, monotonic; injectable for tests.

    Raises:
        StorageError: the file cannot be created.
    """

    def __init__(
        self,
        final_path: Path,
        attrs: Mapping[str, Any],
        streams: Mapping[str, StreamLayout],
        action_shape: tuple[int, ...],
        flush_every_s: float = 1.0,
        wall_clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.final_path = Path(final_path)
        self.path = self.final_path.with_name(self.final_path.name[: -len(FINISHED_SUFFIX)] + PARTIAL_SUFFIX)
        self.flush_every_s = flush_every_s
        self._wall = wall_clock
        self._broken: StorageError | None = None
        self.n_flushes = 0
        try:
            self._file = h5py.File(self.path, "w", libver="latest")
            self._create(attrs, streams, action_shape)
            self._file.swmr_mode = True
        except (OSError, RuntimeError, ValueError) as err:
            self._close_quietly()
            raise StorageError(
                f"cannot create episode file {self.path}: {err}. Check that the folder exists, is "
                f"writable and has free space."
            ) from err
        self._last_flush_wall = self._wall()
        self._last_flush_time: float | None = None
        self._queue: list[tuple[_Buffer, int]] = []  # a flush in progress: (buffer, rows to write)
        logger.info("recording episode to %s", self.path)

    def _create(
        self, attrs: Mapping[str, Any], streams: Mapping[str, StreamLayout], action_shape: tuple[int, ...]
    ) -> None:
        f = self._file
        f.attrs["format"] = FORMAT
        f.attrs["format_version"] = FORMAT_VERSION
        f.attrs["status"] = STATUS_RECORDING
        for key, value in attrs.items():
            f.attrs[key] = value
        chunk = 128
        self._streams: dict[str, _Buffer] = {}
        for path, layout in streams.items():
            group = f.require_group(f"streams/{path}")
            for key, value in layout.attrs.items():
                group.attrs[key] = value
            self._streams[path] = _Buffer(group, layout, chunk)
        step_fields: Fields = {
            "action": np.zeros(action_shape, np.float64),
            "action_time": np.zeros((), np.float64),
            "has_action": np.zeros((), np.bool_),
        }
        for path in streams:
            step_fields[f"index/{path}"] = np.zeros((), np.int64)
        self._steps = _Buffer(f.require_group("steps"), StreamLayout(step_fields), chunk)
        for path in streams:
            self._steps.datasets[f"index/{path}"].attrs["unit"] = "row"

    # -- appending --------------------------------------------------------------------------
    def append_sample(self, stream: str, timestamp: float, values: Mapping[str, npt.ArrayLike]) -> int:
        """Buffer one row of ``stream``; returns its row index."""
        self._check()
        return self._streams[stream].append({"time": timestamp, **values})

    def append_step(
        self, time_s: float, action: npt.ArrayLike | None, action_time: float, indices: Mapping[str, int]
    ) -> int:
        """Buffer one control step (its stream rows must have been appended first)."""
        self._check()
        shape = self._steps.datasets["action"].shape[1:]
        row: dict[str, npt.ArrayLike] = {
            "time": time_s,
            "action": np.full(shape, np.nan) if action is None else action,
            "action_time": action_time,
            "has_action": action is not None,
        }
        for path in self._streams:
            row[f"index/{path}"] = indices.get(path, -1)
        k = self._steps.append(row)
        if self._last_flush_time is None:
            self._last_flush_time = time_s
        if self._queue:
            self._flush_next()
        elif (
            self._wall() - self._last_flush_wall >= self.flush_every_s
            or time_s - self._last_flush_time >= self.flush_every_s - 1e-9
        ):
            # Spread the flush over the next few steps, one buffer per step, so that no single
            # control step pays for all of it; the rows pending now are what this flush writes.
            buffers = [*self._streams.values(), self._steps]
            self._io(lambda: self._check_space(buffers))
            self._queue = [(b, b.pending) for b in buffers]
            self._last_flush_wall = self._wall()
            self._last_flush_time = None
            self._flush_next()
        return k

    @property
    def n_steps(self) -> int:
        return self._steps.written + self._steps.pending

    def _flush_next(self) -> None:
        buf, count = self._queue.pop(0)
        self._io(lambda: buf.write(count))
        if not self._queue:
            self._io(self._file.flush)
            self.n_flushes += 1

    def flush(self) -> None:
        """Write every buffered row now and make it durable in the file.

        Streams are written before steps, so a step never points at a row that is not on disk.

        Raises:
            StorageError: the write failed (disk full ...); earlier flushes stay readable.
        """
        self._check()
        self._queue = []

        def write_all() -> None:
            self._check_space([*self._streams.values(), self._steps])
            for buf in self._streams.values():
                buf.write()
            self._steps.write()
            self._file.flush()  # in SWMR mode this flushes every dataset

        self._io(write_all)
        self.n_flushes += 1
        self._last_flush_wall = self._wall()
        self._last_flush_time = None

    def _io(self, action: Callable[[], None]) -> None:
        try:
            action()
        except (OSError, RuntimeError, ValueError) as err:
            self._broken = StorageError(
                f"writing episode {self.path} failed after {self._steps.written} steps: {err}. "
                f"Free disk space or choose another folder; the steps flushed before stay readable "
                f"(h5py.File(path, 'r', swmr=True))."
            )
            self._close_quietly()
            raise self._broken from err

    # -- ending -----------------------------------------------------------------------------
    def finish(self, attrs: Mapping[str, Any], status: str = STATUS_COMPLETE) -> Path:
        """Flush, close, write the final metadata and rename to the finished name.

        Returns:
            The finished episode's path.
        """
        self.flush()
        rates = {path: _rate(buf.datasets["time"][:]) for path, buf in self._streams.items()}
        self._file.close()
        try:
            with h5py.File(self.path, "r+", libver="latest") as f:
                f.attrs["status"] = status
                for key, value in attrs.items():
                    f.attrs[key] = value
                for path, rate in rates.items():
                    f[f"streams/{path}"].attrs["rate_hz"] = rate
            os.replace(self.path, self.final_path)
            _fsync_dir(self.final_path.parent)
        except (OSError, RuntimeError) as err:
            raise StorageError(f"finishing episode {self.path} failed: {err}") from err
        logger.info("episode %s finished (%d steps, %s)", self.final_path, self._steps.written, status)
        return self.final_path

    def close(self) -> None:
        """Close without finishing (the file stays ``.partial.h5``)."""
        self._close_quietly()

    def _check(self) -> None:
        if self._broken is not None:
            raise self._broken

    def _close_quietly(self) -> None:
        f = getattr(self, "_file", None)
        if f is None:
            return
        self._file = None
        try:
            f.close()
        except Exception as err:
            logger.warning("closing %s after an error failed too: %s", self.path, err)

    def _check_space(self, buffers: list[_Buffer]) -> None:
        """Refuse a flush the disk (or the process's file-size limit) has no room for, before
        HDF5 starts it: a write that fails inside HDF5 leaves handles it cannot close."""
        need = SPACE_MARGIN + sum(b.chunk_bytes + b.pending_bytes() for b in buffers)
        stat = os.statvfs(self.path.parent)
        free = stat.f_bavail * stat.f_frsize
        limit = resource.getrlimit(resource.RLIMIT_FSIZE)[0]
        if limit != resource.RLIM_INFINITY:
            free = min(free, limit - self.path.stat().st_size)
        if free < need:
            raise OSError(errno.ENOSPC, f"{max(free, 0) / 1e6:.1f} MB free for the episode file, a "
                                        f"flush needs up to {need / 1e6:.1f} MB")


def _rate(times: npt.NDArray[np.float64]) -> float:
    """Hz from the median interval; 0 with fewer than two distinct samples."""
    if times.size < 2:
        return 0.0
    dt = np.diff(times)
    dt = dt[dt > 0]
    return float(1.0 / np.median(dt)) if dt.size else 0.0


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
