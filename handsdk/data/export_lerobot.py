"""Recorded episodes as a LeRobot dataset (format v3.0, what LeRobot 0.4 and later read).

LeRobot's layout (https://huggingface.co/docs/lerobot/lerobot-dataset-v3)::

    meta/info.json                          format version, fps, every feature's dtype, shape, names
    meta/stats.json                         min, max, mean, std, count of every feature
    meta/tasks.parquet                      task text -> task_index
    meta/episodes/chunk-000/file-000.parquet  one row per episode: length, tasks, where its rows and
                                            video frames are
    data/chunk-000/file-NNN.parquet         one row per frame (one file per episode here)
    videos/<key>/chunk-000/file-NNN.mp4     one H.264 video per episode and camera

Features: ``observation.state`` (joint positions, rad), ``observation.velocity`` (rad/s),
``action`` (the target sent, rad), ``observation.tactile.<finger>`` (taxel forces, N, taxels x
3), ``observation.force_torque.<finger>`` (fx fy fz N, tx ty tz N*m), ``observation.stage``
(m) and ``observation.images.<camera>`` (video).

**Resampling.** LeRobot holds every feature at one frame rate; a handsdk episode keeps each
device at its own. Frame ``k`` is at ``t0 + k / fps`` (``t0``: the first control step), and
holds every stream's newest sample at or before that time (nearest previous; before a stream's
first sample, that first sample). The action is the target of the newest control step at or
before the frame (the last one sent where that step sent none; the measured positions before any
was sent). ``info.json`` says so under ``handsdk.resampling``. The frame rate defaults to the
control rate.
"""

from __future__ import annotations

import importlib
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import numpy as np
import numpy.typing as npt

from handsdk.data.episode import Episode, Stream
from handsdk.extras import missing_extra
from handsdk.interfaces.errors import ConfigurationError

__all__ = ["CODEBASE_VERSION", "RESAMPLING", "LeRobotExport", "export_lerobot"]

CODEBASE_VERSION = "v3.0"  # LeRobot's dataset format version (info.json "codebase_version")
CHUNK_SIZE = 1000  # files per chunk folder, LeRobot's default
CHUNK_FILE = "chunk-{chunk:03d}/file-{file:03d}"
RESAMPLING = ("nearest previous: frame k at t0 + k/fps holds each stream's newest sample at or before it"
              " (its first before any); action: the newest control step's target, the last sent where it"
              " sent none, the measured positions before any")
VIDEO_CODEC = "libx264"  # H.264 in yuv420p: what LeRobot's decoders (torchcodec, PyAV) all read

Frames = dict[str, npt.NDArray[Any]]  # feature -> (frames, ...) array


@dataclass(frozen=True)
class LeRobotExport:
    """What :func:`export_lerobot` wrote."""

    root: Path
    episodes: int
    frames: int
    fps: int
    features: dict[str, dict[str, Any]]


def export_lerobot(paths: Sequence[str | Path], out: str | Path, fps: int | None = None,
                   robot_type: str = "handsdk") -> LeRobotExport:
    """Write the episodes at ``paths`` as one LeRobot dataset under ``out`` (a new or empty folder).

    Raises:
        ConfigurationError: no episodes, ``out`` not empty, no hand, episodes with different streams, a
            camera with odd image sides (H.264 in 4:2:0 needs even ones), ``fps`` below 1.
        EpisodeFormatError, EpisodeCorruptError, EpisodeEmptyError: an episode that does not open
            or has no steps.
    """
    root = Path(out)
    if not paths:
        raise ConfigurationError("no episodes to export")
    if root.exists() and any(root.iterdir()):
        raise ConfigurationError(f"{root} is not empty; export into a new folder")
    for module in ("pyarrow", "av"):
        try:
            importlib.import_module(module)
        except ImportError as err:
            raise missing_extra(module, "LeRobot exports") from err
    episodes = [Episode.open(p).require_steps("export") for p in paths]
    rate = fps if fps is not None else round(1.0 / float(np.median(np.diff(episodes[0].steps.time))))
    if rate < 1:
        raise ConfigurationError(f"the frame rate must be at least 1 fps, not {rate}")
    streams = sorted(episodes[0].streams)
    if "hand" not in streams:
        raise ConfigurationError(f"{episodes[0].path.name} has no hand stream: LeRobot's state and action are"
                                 " the hand's")
    for ep in episodes[1:]:
        if sorted(ep.streams) != streams:
            raise ConfigurationError(f"{ep.path.name} has streams {sorted(ep.streams)}, the first episode"
                                     f" {streams}: one dataset holds episodes of one rig")
    tasks = list(dict.fromkeys(_task_text(ep) for ep in episodes))
    first = True
    features: dict[str, dict[str, Any]] = {}
    rows: list[dict[str, Any]] = []
    stats: dict[str, list[npt.NDArray[Any]]] = {}
    total = 0
    for index, ep in enumerate(episodes):
        frames, videos = _resample(ep, rate)
        n = len(frames["timestamp"])
        frames["frame_index"] = np.arange(n, dtype=np.int64)
        frames["episode_index"] = np.full(n, index, dtype=np.int64)
        frames["index"] = np.arange(total, total + n, dtype=np.int64)
        frames["task_index"] = np.full(n, tasks.index(_task_text(ep)), dtype=np.int64)
        if first:
            features = _features(ep, frames, videos, rate)
            first = False
        where = {"chunk": index // CHUNK_SIZE, "file": index % CHUNK_SIZE}
        _write_parquet(root / "data" / f"{CHUNK_FILE.format(**where)}.parquet", frames)
        row: dict[str, Any] = {"episode_index": index, "tasks": [_task_text(ep)], "length": n,
                               "data/chunk_index": where["chunk"], "data/file_index": where["file"],
                               "dataset_from_index": total, "dataset_to_index": total + n}
        for key, images in videos.items():
            _write_video(root / "videos" / key / f"{CHUNK_FILE.format(**where)}.mp4", images, rate, key)
            row |= {f"videos/{key}/chunk_index": where["chunk"], f"videos/{key}/file_index": where["file"],
                    f"videos/{key}/from_timestamp": 0.0, f"videos/{key}/to_timestamp": n / rate}
            stats.setdefault(key, []).append(images.reshape(-1, 3) / 255.0)
        row |= {"meta/episodes/chunk_index": 0, "meta/episodes/file_index": 0}
        rows.append(row)
        for key, values in frames.items():
            stats.setdefault(key, []).append(values)
        total += n
    _write_parquet(root / "meta" / "episodes" / f"{CHUNK_FILE.format(chunk=0, file=0)}.parquet",
                   {key: [r[key] for r in rows] for key in rows[0]})
    _write_tasks(root / "meta" / "tasks.parquet", tasks)
    (root / "meta" / "stats.json").write_text(json.dumps(
        {key: _stats(np.concatenate(parts), features[key]["dtype"] == "video") for key, parts in stats.items()},
        indent=1))
    info = {"codebase_version": CODEBASE_VERSION, "robot_type": robot_type, "total_episodes": len(episodes),
            "total_frames": total, "total_tasks": len(tasks), "chunks_size": CHUNK_SIZE,
            "data_files_size_in_mb": 100, "video_files_size_in_mb": 200, "fps": rate,
            "splits": {"train": f"0:{len(episodes)}"},
            "data_path": "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet",
            "video_path": "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4" if any(
                f["dtype"] == "video" for f in features.values()) else None,
            "features": features,
            "handsdk": {"resampling": RESAMPLING, "episodes": [str(ep.path) for ep in episodes]}}
    (root / "meta" / "info.json").write_text(json.dumps(info, indent=1))
    return LeRobotExport(root, len(episodes), total, rate, features)


def _task_text(ep: Episode) -> str:
    """The episode's task as LeRobot's task text: its name, else its task parameter."""
    return ep.task or f"task parameter {ep.task_parameter:+g}"


def _rows_at(stream_time: npt.NDArray[np.float64], times: npt.NDArray[np.float64]) -> npt.NDArray[np.intp]:
    """Each time's newest sample at or before it (the first before any)."""
    return np.clip(np.searchsorted(stream_time, times, side="right") - 1, 0, None)


def _resample(ep: Episode, fps: int) -> tuple[Frames, dict[str, npt.NDArray[np.uint8]]]:
    """The episode's features at ``fps`` (nearest previous sample), and its cameras' frames."""
    t0 = float(ep.steps.time[0])
    n = int(np.floor((float(ep.steps.time[-1]) - t0) * fps + 1e-9)) + 1
    times = t0 + np.arange(n) / fps
    frames: Frames = {"timestamp": (times - t0).astype(np.float32)}
    videos: dict[str, npt.NDArray[np.uint8]] = {}
    for path, stream in sorted(ep.streams.items()):
        at = _rows_at(stream.time, times)
        for key, values in _stream_features(path, stream).items():
            frames[key] = values[at]
        if stream.attrs.get("role") == "camera":
            videos[f"observation.images.{stream.attrs.get('name', path.split('/')[-1])}"] = stream.fields["image"][at]
    hand = ep.stream("hand").fields["positions"][_rows_at(ep.stream("hand").time, times)].astype(np.float32)
    frames["action"] = _held_actions(ep, times, hand)
    return frames, videos


def _stream_features(path: str, stream: Stream) -> dict[str, npt.NDArray[np.float32]]:
    """A stream's LeRobot features (float32), by key; cameras are videos, not features here."""
    role, name = stream.attrs.get("role", path), path.split("/")[-1]
    f = stream.fields
    if role == "hand":
        return {"observation.state": f["positions"].astype(np.float32),
                **({"observation.velocity": f["velocities"].astype(np.float32)} if "velocities" in f else {})}
    if role == "tactile":
        return {f"observation.tactile.{name}": f["forces"].astype(np.float32)}
    if role == "force_torque":
        return {f"observation.force_torque.{name}": np.concatenate([f["force"], f["torque"]], axis=1).astype(np.float32)}
    if role == "stage":
        return {"observation.stage": f["position"].astype(np.float32)}
    return {}


def _held_actions(ep: Episode, times: npt.NDArray[np.float64], hand: npt.NDArray[np.float32]) -> npt.NDArray[np.float32]:
    """(frames, joints) the target of the newest step at or before each frame, held over steps
    that sent none, the measured positions before the first one."""
    steps = ep.steps
    sent = np.where(steps.has_action, np.arange(len(steps)), -1)
    last_sent = np.maximum.accumulate(sent)[_rows_at(steps.time, times)]
    actions = hand.copy()
    has = last_sent >= 0
    actions[has] = steps.action[last_sent[has]]
    return actions


def _features(ep: Episode, frames: Frames, videos: dict[str, npt.NDArray[np.uint8]], fps: int) -> dict[str, Any]:
    """info.json's features: dtype, shape and names of each."""
    n_joints = frames["observation.state"].shape[1]
    joints = [f"joint_{i}" for i in range(n_joints)]
    names: dict[str, Any] = {"observation.state": joints, "observation.velocity": joints, "action": joints,
                             "observation.stage": ["x", "y", "z"]}
    units = {"observation.state": "rad", "observation.velocity": "rad/s", "action": "rad", "observation.stage": "m"}
    features: dict[str, Any] = {}
    for key, values in frames.items():
        if key.startswith("observation.tactile."):
            names[key], units[key] = ["taxel", "axis"], "N"
        elif key.startswith("observation.force_torque."):
            names[key], units[key] = ["fx", "fy", "fz", "tx", "ty", "tz"], "N, N*m"
        shape = list(values.shape[1:]) or [1]
        features[key] = {"dtype": str(values.dtype), "shape": shape, "names": names.get(key)}
        if key in units:
            features[key]["unit"] = units[key]
    for key, images in videos.items():
        h, w = images.shape[1:3]
        features[key] = {"dtype": "video", "shape": [int(h), int(w), 3], "names": ["height", "width", "channels"],
                         "info": {"video.height": int(h), "video.width": int(w), "video.codec": "h264",
                                  "video.pix_fmt": "yuv420p", "video.is_depth_map": False, "video.fps": fps,
                                  "video.channels": 3, "has_audio": False}}
    return features


def _stats(values: npt.NDArray[Any], image: bool) -> dict[str, Any]:
    """min, max, mean, std and count over the frames (per channel, shaped (3, 1, 1), for images)."""
    data = values.astype(np.float64)
    out = {"min": data.min(axis=0), "max": data.max(axis=0), "mean": data.mean(axis=0), "std": data.std(axis=0)}
    shaped = {k: (v.reshape(3, 1, 1) if image else np.atleast_1d(v)).tolist() for k, v in out.items()}
    return shaped | {"count": [int(data.shape[0])]}


def _write_parquet(path: Path, columns: dict[str, npt.NDArray[Any]] | dict[str, list[Any]]) -> None:
    """One row per entry; arrays of fixed shape become nested fixed-size lists."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    def column(values: npt.NDArray[Any] | list[Any]) -> pa.Array:
        if isinstance(values, list):
            return pa.array(values)
        flat = pa.array(values.reshape(-1))
        for size in reversed(values.shape[1:]):
            flat = pa.FixedSizeListArray.from_arrays(flat, size)
        return flat

    path.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(pa.table({key: column(v) for key, v in columns.items()}), path)


def _write_tasks(path: Path, tasks: list[str]) -> None:
    """``tasks.parquet``: task_index with the task text as the (pandas) index, as LeRobot reads it."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    pandas = {"index_columns": ["task"], "column_indexes": [],
              "columns": [{"name": "task_index", "field_name": "task_index", "pandas_type": "int64",
                           "numpy_type": "int64", "metadata": None},
                          {"name": "task", "field_name": "task", "pandas_type": "unicode", "numpy_type": "object",
                           "metadata": None}]}
    table = pa.table({"task_index": pa.array(range(len(tasks)), pa.int64()), "task": pa.array(tasks)})
    pq.write_table(table.replace_schema_metadata({"pandas": json.dumps(pandas)}), path)


def _write_video(path: Path, images: npt.NDArray[np.uint8], fps: int, key: str) -> None:
    """An H.264 video of (frames, H, W, 3) RGB images at ``fps``."""
    import av

    h, w = images.shape[1:3]
    if h % 2 or w % 2:
        raise ConfigurationError(f"{key}: {w}x{h} images; H.264 (4:2:0) needs even sides")
    path.parent.mkdir(parents=True, exist_ok=True)
    with av.open(str(path), "w") as container:
        stream = cast("av.video.stream.VideoStream", container.add_stream(VIDEO_CODEC, rate=fps))
        stream.width, stream.height, stream.pix_fmt = w, h, "yuv420p"
        for image in images:
            container.mux(stream.encode(av.VideoFrame.from_ndarray(np.ascontiguousarray(image), format="rgb24")))
        container.mux(stream.encode(None))
