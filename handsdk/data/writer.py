"""Writing one episode file so that a crash loses at most ``flush_every_s`` of it.

The file is HDF5 in single-writer/multiple-reader (SWMR) mode: every dataset is created up front,
rows are buffered in memory and appended in flushes, and each flush leaves the file consistent
on disk. The bound is hard: a step is never held in memory alone for longer than
``flush_every_s``, by episode time or wall time. A flush starts once the rows held reach half of
it and is spread over the next steps (a slice of at most ``SLICE_BYTES`` per step, streams
first, then the steps table and the file flush); should a step reach the bound before the spread
flush ends, the rest is written at once. A process
killed with SIGKILL therefore leaves ``episode_NNNNNN.partial.h5`` readable up to its last flush
(``h5py.File(path, "r", swmr=True)``). A finished episode is closed, its final metadata and
digest written, and renamed to ``episode_NNNNNN.h5`` atomically, so finished episodes are never
touched again.

Every dataset has HDF5's Fletcher-32 checksum per chunk, so damage is detected on reading;
taxel and image streams are also compressed (deflate, which every HDF5 reader has, after
byte-shuffle; an image is a chunk of its own, compressed in the step that writes it). Memory holds at most one flush interval of rows, however long the episode.
This module knows nothing about rigs; :mod:`handsdk.data.recorder` feeds it.
"""

from __future__ import annotations

import errno
import logging
import math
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

from handsdk.data.errors import RecordingError, StorageError
from handsdk.data.integrity import DIGEST_ATTR, metadata_digest, writer_identity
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
from handsdk.interfaces.errors import ConfigurationError

__all__ = ["EpisodeWriter", "StorageError", "StreamLayout"]

logger = logging.getLogger(__name__)

SPACE_MARGIN = 1 << 20  # bytes kept free beyond a flush's data and new chunks (HDF5 metadata)
CHUNK_ROWS = 128  # rows per chunk at most ...
CHUNK_BYTES = 1 << 20  # ... and bytes per chunk at most (HDF5's default chunk cache per dataset)
MIN_COMPRESSED_CHUNK_ROWS = 8
WHOLE_ROW_CHUNK_BYTES = 1 << 16  # a compressed row this big (an image) is a chunk of its own
SLICE_BYTES = 1 << 18  # the most a spread flush writes in one control step
DEFLATE_LEVEL = 1  # fastest deflate: most of the gain (shuffled taxels, images) at least cost


@dataclass
class StreamLayout:
    """What one stream holds: a prototype array per field (shape and dtype of one row), the
    attributes of its group (role, name, backend, layout JSON ...) and whether to compress it."""

    fields: Fields
    attrs: dict[str, Any] = field(default_factory=dict)
    compress: bool = False


class _Buffer:
    """Rows of one stream waiting for the next flush."""

    def __init__(self, group: h5py.Group, layout: StreamLayout, compressed_rows: int = CHUNK_ROWS) -> None:
        self.group = group
        self.names = ["time", *layout.fields]
        self.datasets: dict[str, h5py.Dataset] = {}
        protos: dict[str, npt.NDArray[Any]] = {"time": np.zeros((), np.float64), **layout.fields}
        for name, proto in protos.items():
            proto = np.asarray(proto)
            dtype = np.bool_ if proto.dtype == np.bool_ else proto.dtype
            compress = layout.compress and name != "time"
            rows = max(1, min(compressed_rows if compress else CHUNK_ROWS, CHUNK_BYTES // max(1, proto.nbytes)))
            filters: dict[str, Any] = {"fletcher32": True}
            whole_rows = compress and proto.nbytes >= WHOLE_ROW_CHUNK_BYTES
            if compress:
                filters.update(compression="gzip", compression_opts=DEFLATE_LEVEL, shuffle=True)
                rows = 1 if whole_rows else rows
            ds = group.create_dataset(
                name, shape=(0, *proto.shape), maxshape=(None, *proto.shape), dtype=dtype,
                chunks=(rows, *proto.shape), **filters,
            )
            if whole_rows:
                del ds  # closed, so that opening it again sets its chunk cache
                ds = _uncached(group, name)
            ds.attrs["unit"] = UNITS.get(name.split("/")[-1], "")
            self.datasets[name] = ds
        self.shapes = {name: np.shape(proto) for name, proto in protos.items()}
        self.row_bytes = sum(ds.dtype.itemsize * int(np.prod(ds.shape[1:])) for ds in self.datasets.values())
        self.chunk_bytes = sum(ds.dtype.itemsize * int(np.prod(ds.chunks)) for ds in self.datasets.values())
        self.rows: dict[str, list[npt.NDArray[Any]]] = {name: [] for name in self.names}
        self.written = 0
        self.pending = 0

    def append(self, values: Mapping[str, npt.ArrayLike]) -> int:
        for name in self.names:
            row = np.asarray(values[name])
            if row.shape != self.shapes[name]:
                raise RecordingError(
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


def _uncached(group: h5py.Group, name: str) -> h5py.Dataset:
    """A dataset opened without a chunk cache: each chunk (an image) is then compressed and
    written as it is written, in the step of the spread flush that writes it, not all at the
    file flush. (HDF5 keeps the cache of a dataset's first open handle.)"""
    dapl = h5py.h5p.create(h5py.h5p.DATASET_ACCESS)
    dapl.set_chunk_cache(0, 0, 1.0)
    return h5py.Dataset(h5py.h5d.open(group.id, name.encode(), dapl=dapl))


def _append_rows(ds: h5py.Dataset, start: int, rows: npt.NDArray[Any]) -> None:
    """Grow ``ds`` and write ``rows`` at ``start`` through the low-level API (the high-level
    slice assignment costs several times more per call, and a flush makes ~30 of them)."""
    rows = np.ascontiguousarray(rows, dtype=ds.dtype)
    ds.id.set_extent((start + rows.shape[0], *rows.shape[1:]))
    file_space = ds.id.get_space()
    file_space.select_hyperslab((start,) + (0,) * (rows.ndim - 1), rows.shape)
    ds.id.write(h5py.h5s.create_simple(rows.shape), file_space, rows)


@dataclass(frozen=True)
class _Moment:
    """When a step was appended: its episode time and the wall time."""

    time: float
    wall: float

    def since(self, earlier: _Moment) -> float:
        return max(self.time - earlier.time, self.wall - earlier.wall)


class EpisodeWriter:
    """Append-only writer of one episode.

    Args:
        final_path: where the finished episode goes (``.../episode_000003.h5``); while recording,
            the file is ``.../episode_000003.partial.h5``.
        attrs: root attributes known at the start (rig, task, object ...), JSON-ready scalars or
            strings.
        streams: stream path (``"tactile/index"``) -> its layout.
        action_shape: shape of one action row, e.g. ``(16,)``.
        flush_every_s: the longest span (s of episode time, or of wall time) held only in memory:
            a SIGKILL loses at most this much.
        wall_clock: seconds, monotonic; injectable for tests.
        compression: compress the streams whose layout asks for it.
        step_period_s: the control period, if known: compressed chunks are then sized to a
            quarter of a flush (a compressed chunk that a flush leaves part-filled is written
            anew, elsewhere in the file, by the next one; small chunks keep that waste small).

    Raises:
        StorageError: the file cannot be created.
        ConfigurationError: ``flush_every_s`` is not positive.
    """

    def __init__(
        self,
        final_path: Path,
        attrs: Mapping[str, Any],
        streams: Mapping[str, StreamLayout],
        action_shape: tuple[int, ...],
        flush_every_s: float = 1.0,
        wall_clock: Callable[[], float] = time.monotonic,
        compression: bool = True,
        step_period_s: float | None = None,
    ) -> None:
        self.final_path = Path(final_path)
        self.path = self.final_path.with_name(self.final_path.name[: -len(FINISHED_SUFFIX)] + PARTIAL_SUFFIX)
        self.flush_every_s = check_flush_interval(flush_every_s)
        self._wall = wall_clock
        self._broken: StorageError | None = None
        self.n_flushes = 0
        self.durable_steps = 0  # steps a reader finds after a crash now
        if not compression:
            streams = {p: StreamLayout(s.fields, s.attrs) for p, s in streams.items()}
        try:
            self._file = h5py.File(self.path, "w", libver="latest")
            self._create(attrs, streams, action_shape, _compressed_chunk_rows(self.flush_every_s, step_period_s))
            self._file.attrs[DIGEST_ATTR] = metadata_digest(self._file, with_shapes=False)
            self._file.swmr_mode = True
        except (OSError, RuntimeError, ValueError) as err:
            self._close_quietly()
            raise StorageError(
                f"cannot create episode file {self.path}: {err}. Check that the folder exists, is "
                f"writable and has free space."
            ) from err
        self._previous: _Moment | None = None  # the last step appended
        self._oldest: _Moment | None = None  # the oldest step not yet durable
        self._oldest_unqueued: _Moment | None = None  # ... of those a spread flush does not write
        self._queue: list[tuple[_Buffer, int]] = []  # a spread flush: (buffer, rows) per step
        logger.info("recording episode to %s", self.path)

    def _create(
        self, attrs: Mapping[str, Any], streams: Mapping[str, StreamLayout], action_shape: tuple[int, ...],
        compressed_rows: int,
    ) -> None:
        f = self._file
        f.attrs["format"] = FORMAT
        f.attrs["format_version"] = FORMAT_VERSION
        f.attrs["status"] = STATUS_RECORDING
        for key, value in {**writer_identity(), **attrs}.items():
            f.attrs[key] = value
        self._streams: dict[str, _Buffer] = {}
        for path, layout in streams.items():
            group = f.require_group(f"streams/{path}")
            for key, value in layout.attrs.items():
                group.attrs[key] = value
            self._streams[path] = _Buffer(group, layout, compressed_rows)
        step_fields: Fields = {
            "action": np.zeros(action_shape, np.float64),
            "action_time": np.zeros((), np.float64),
            "has_action": np.zeros((), np.bool_),
        }
        for path in streams:
            step_fields[f"index/{path}"] = np.zeros((), np.int64)
        self._steps = _Buffer(f.require_group("steps"), StreamLayout(step_fields))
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
        """Buffer one control step (its stream rows must have been appended first); when it
        returns, every step older than ``flush_every_s`` is durable.

        Raises:
            StorageError: the write failed (disk full ...); earlier flushes stay readable.
        """
        self._check()
        row: dict[str, npt.ArrayLike] = {
            "time": time_s,
            "action": np.full(self._steps.shapes["action"], np.nan) if action is None else action,
            "action_time": action_time,
            "has_action": action is not None,
        }
        for path in self._streams:
            row[f"index/{path}"] = indices.get(path, -1)
        k = self._steps.append(row)
        now = _Moment(float(time_s), self._wall())
        period = 0.0 if self._previous is None else now.since(self._previous)
        self._previous = now
        self._oldest = self._oldest or now
        self._oldest_unqueued = self._oldest_unqueued or now
        # Held only in memory once this step is in: from the oldest such step to this one, plus
        # the interval this step stands for (so N steps of period p count N * p).
        held = now.since(self._oldest) + period
        if held >= self.flush_every_s - 1e-9:
            self._flush_all()  # the bound: whatever a spread flush has not written yet, now
        elif self._queue:
            # as many slices as keep the rest within the steps left before the bound (one
            # normally; more when steps come slowly), so the bound rarely has to write it all
            steps_left = max(1.0, (self.flush_every_s - held) / max(period, 1e-6) - 1.0)
            for _ in range(math.ceil(len(self._queue) / steps_left)):
                self._flush_next()
        elif held >= self.flush_every_s / 2:
            self._start_spread_flush()
        return k

    @property
    def n_steps(self) -> int:
        return self._steps.written + self._steps.pending

    def _start_spread_flush(self) -> None:
        """Queue the rows held now, in slices of at most ``SLICE_BYTES``, streams before steps."""
        buffers = [*self._streams.values(), self._steps]
        self._io(lambda: self._check_space(buffers))
        for buf in buffers:
            rows_per_slice = max(1, SLICE_BYTES // max(1, buf.row_bytes))
            left = buf.pending
            while left > 0:
                n = min(rows_per_slice, left)
                left -= n
                self._queue.append((buf, n))
        self._oldest_unqueued = None
        self._flush_next()

    def _flush_next(self) -> None:
        buf, count = self._queue.pop(0)
        self._io(lambda: buf.write(count))
        if not self._queue:
            self._io(self._file.flush)
            self._made_durable(self._oldest_unqueued)

    def _flush_all(self) -> None:
        def write_all() -> None:
            self._check_space([*self._streams.values(), self._steps])
            for buf in self._streams.values():
                buf.write()
            self._steps.write()
            self._file.flush()  # in SWMR mode this flushes every dataset, streams before steps

        self._queue = []
        self._io(write_all)
        self._oldest_unqueued = None
        self._made_durable(None)

    def _made_durable(self, oldest_held: _Moment | None) -> None:
        """Every step written is on disk; ``oldest_held`` is the oldest step still in memory."""
        self.n_flushes += 1
        self.durable_steps = self._steps.written
        self._oldest = oldest_held

    def flush(self) -> None:
        """Write every buffered row now and make it durable in the file.

        Streams are written before steps, so a step never points at a row that is not on disk.

        Raises:
            StorageError: the write failed (disk full ...); earlier flushes stay readable.
        """
        self._check()
        self._flush_all()

    def _io(self, action: Callable[[], None]) -> None:
        try:
            action()
        except (OSError, RuntimeError, ValueError) as err:
            self._broken = StorageError(
                f"writing episode {self.path} failed after {self.durable_steps} steps: {err}. "
                f"Free disk space or choose another folder; the steps flushed before stay readable "
                f"(h5py.File(path, 'r', swmr=True))."
            )
            self._close_quietly()
            raise self._broken from err

    # -- ending -----------------------------------------------------------------------------
    def finish(self, attrs: Mapping[str, Any], status: str = STATUS_COMPLETE) -> Path:
        """Flush, close, write the final metadata and its digest, and rename to the finished name.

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
                f.attrs[DIGEST_ATTR] = metadata_digest(f, with_shapes=True)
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


def check_flush_interval(flush_every_s: float) -> float:
    """``flush_every_s`` if it is a positive number of seconds.

    Raises:
        ConfigurationError: it is not.
    """
    if not np.isfinite(flush_every_s) or flush_every_s <= 0:
        raise ConfigurationError(f"flush_every_s must be a positive number of seconds, not {flush_every_s}")
    return float(flush_every_s)


def _compressed_chunk_rows(flush_every_s: float, step_period_s: float | None) -> int:
    """Rows per compressed chunk: a quarter of the steps of one spread flush (half the bound)."""
    if step_period_s is None or step_period_s <= 0:
        return CHUNK_ROWS
    per_flush = flush_every_s / 2 / step_period_s
    return int(np.clip(per_flush // 4, MIN_COMPRESSED_CHUNK_ROWS, CHUNK_ROWS))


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
