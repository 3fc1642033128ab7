"""Glove streams: recorded to HDF5 beside the episodes, and replayed through the Glove role.

Layout (the episode format's conventions, ``handsdk/data/schema.py``)::

    /                          attrs: format "handsdk.episode", format_version, status, glove (JSON)
    /streams/glove/<name>      time (N,) s · raw (N, 22) counts · angles (N, 22) rad

A replayed glove serves one recorded frame per :meth:`ReplayGlove.step`; its clock is the
recorded time.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import ClassVar

import h5py
import numpy as np

from handsdk.data.schema import FORMAT, FORMAT_VERSION, STATUS_COMPLETE
from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.glove import Glove, GloveSpec
from handsdk.interfaces.samples import FloatArray


def record_glove(glove: Glove, path: Path, n_frames: int, advance: Callable[[], None]) -> Path:
    """Read ``n_frames`` frames from a connected glove, ``advance`` between them, and write them."""
    frames = []
    for _ in range(n_frames):
        frames.append(glove.read())
        advance()
    spec = glove.spec
    with h5py.File(path, "w") as f:
        f.attrs.update({"format": FORMAT, "format_version": FORMAT_VERSION, "status": STATUS_COMPLETE,
                        "glove": json.dumps({"model": spec.model, "sensor_names": list(spec.sensor_names),
                                             "gain": spec.gain.tolist(), "offset": spec.offset.tolist()})})
        group = f.create_group(f"streams/glove/{glove.name}")
        for name, unit, values in (("time", "s", [fr.timestamp for fr in frames]),
                                   ("raw", "counts", [fr.raw for fr in frames]),
                                   ("angles", "rad", [fr.angles for fr in frames])):
            group.create_dataset(name, data=np.asarray(values, dtype=np.float64)).attrs["unit"] = unit
    return path


class ReplayGlove(Glove):
    """A glove serving a recorded stream, one frame per :meth:`step`."""

    backend: ClassVar[str] = "replay"

    def __init__(self, name: str, path: str | Path, stream: str | None = None) -> None:
        try:
            with h5py.File(path, "r") as f:
                meta = json.loads(f.attrs["glove"])
                group = f[f"streams/glove/{stream or name}"]
                self._time = np.array(group["time"], dtype=np.float64)
                self._raw = np.array(group["raw"], dtype=np.float64)
        except (OSError, KeyError) as err:
            raise ConfigurationError(f"no glove stream {stream or name!r} in {path}: {err}") from err
        spec = GloveSpec(meta["model"], tuple(meta["sensor_names"]), np.array(meta["gain"]), np.array(meta["offset"]))
        self._row = 0
        super().__init__(name, spec, clock=self)

    def now(self) -> float:
        return float(self._time[self._row])

    @property
    def is_finished(self) -> bool:
        return self._row >= len(self._time) - 1

    def step(self) -> None:
        """The next recorded frame (the last one stays once the stream ends)."""
        self._row = min(self._row + 1, len(self._time) - 1)

    def _read(self) -> tuple[float, FloatArray]:
        return float(self._time[self._row]), self._raw[self._row]
