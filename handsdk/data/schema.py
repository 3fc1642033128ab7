"""The on-disk layout of one episode, shared by the writer, the reader and the docs.

One HDF5 file per episode (``docs/data.md`` says why HDF5)::

    /                       attrs: format, format_version, status, rig, task, ..., outcome (JSON)
    /streams/hand           time (N,) s · positions (N, 16) rad · velocities (N, 16) rad/s
    /streams/tactile/index  time · counts (N, 24, 3) counts · forces (N, 24, 3) N   attrs: layout
    /streams/force_torque/index   time · force (N, 3) N · torque (N, 3) N*m
    /streams/stage          time · position (N, 3) m · is_idle (N,) · is_homed (N,)
    /streams/camera/<name>  time · image (N, H, W, 3) uint8 RGB   attrs: stream_mode, camera spec
    /steps                  time (K,) s · action (K, 16) rad · has_action (K,)
                            · index/<stream> (K,) int: row of each stream observed at step k

Each stream holds a device's own samples at its own rate with its own timestamps (a sample whose
timestamp did not change since the last step is not stored twice). Step ``k`` is one control
step: the observation the controller saw (rows ``index/<stream>[k]``) *before* it sent
``action[k]``, the target that actually went out after safety.

Every dataset carries a ``unit`` attribute and HDF5's Fletcher-32 checksum per chunk; the root's
``metadata_sha256`` covers every attribute and the layout (:mod:`handsdk.data.integrity`). Structured metadata is stored as JSON strings so any
HDF5 reader gets it without handsdk. This module imports only numpy, the sample types and the data errors.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from typing import Any

import numpy as np
import numpy.typing as npt

from handsdk.data.errors import RecordingError
from handsdk.interfaces.layout import TactileLayout
from handsdk.interfaces.samples import CameraImage, HandState, StageState, TactileFrame, Wrench

FORMAT = "handsdk.episode"
FORMAT_VERSION = 2  # 2: per-chunk Fletcher-32, compressed taxels and images, metadata digest, writer
FINISHED_SUFFIX = ".h5"
PARTIAL_SUFFIX = ".partial.h5"

STATUS_RECORDING = "recording"  # still being written, or the writer died
STATUS_COMPLETE = "complete"
STATUS_ABORTED = "aborted"  # the episode ended by an exception; what was recorded is kept

UNITS: dict[str, str] = {
    "time": "s",
    "positions": "rad",
    "velocities": "rad/s",
    "torques": "N*m",
    "spring_displacements": "rad",
    "joint_angles": "rad",
    "counts": "counts",
    "forces": "N",
    "force": "N",
    "torque": "N*m",
    "position": "m",
    "is_idle": "bool",
    "is_homed": "bool",
    "action": "rad",
    "action_time": "s",
    "has_action": "bool",
    "image": "rgb8",
}

Fields = dict[str, npt.NDArray[Any]]


def stream_path(role: str, name: str) -> str:
    """``"hand"``, ``"stage"``, or ``"tactile/index"``, ``"force_torque/thumb"``."""
    return role if name in ("", role) else f"{role}/{name}"


def sample_fields(sample: object) -> Fields:
    """The arrays one sample contributes to its stream (``time`` excluded)."""
    if isinstance(sample, HandState):
        out: Fields = {"positions": sample.positions, "velocities": sample.velocities}
        for optional in ("torques", "spring_displacements", "joint_angles"):
            value = getattr(sample, optional)
            if value is not None:
                out[optional] = value
        return out
    if isinstance(sample, TactileFrame):
        return {"counts": sample.counts, "forces": sample.forces}
    if isinstance(sample, Wrench):
        return {"force": sample.force, "torque": sample.torque}
    if isinstance(sample, StageState):
        return {
            "position": sample.position,
            "is_idle": np.asarray(sample.is_idle),
            "is_homed": np.asarray(sample.is_homed),
        }
    if isinstance(sample, CameraImage):
        return {"image": sample.image}
    raise RecordingError(f"cannot record a {type(sample).__name__}: not a HandState, TactileFrame, Wrench, "
                         f"StageState or CameraImage")


def layout_to_dict(layout: TactileLayout) -> dict[str, Any]:
    """A JSON-ready description of a tactile layout (enough to rebuild it without the package)."""
    return {
        "name": layout.name,
        "model": layout.model,
        "grid_shape": list(layout.grid_shape),
        "cells": layout.cells.tolist(),
        "pitch_m": layout.pitch.tolist(),
        "surface": layout.surface,
        "rest_counts": layout.rest_counts.tolist(),
        "counts_per_newton": layout.counts_per_newton.tolist(),
        "saturation_counts": list(layout.saturation_counts),
        "max_normal_force_n": layout.max_normal_force,
        "source": layout.source,
    }


def layout_from_dict(data: Mapping[str, Any]) -> TactileLayout:
    """Inverse of :func:`layout_to_dict`."""
    return TactileLayout(
        name=str(data["name"]),
        model=str(data.get("model", "")),
        grid_shape=(int(data["grid_shape"][0]), int(data["grid_shape"][1])),
        cells=np.array(data["cells"], dtype=np.int64).reshape(-1, 2),
        pitch=np.array(data["pitch_m"], dtype=float),
        surface=str(data["surface"]),
        rest_counts=np.array(data["rest_counts"], dtype=float),
        counts_per_newton=np.array(data["counts_per_newton"], dtype=float),
        saturation_counts=(float(data["saturation_counts"][0]), float(data["saturation_counts"][1])),
        max_normal_force=float(data["max_normal_force_n"]),
        source=str(data.get("source", "")),
    )


def to_json(value: object) -> str:
    """JSON for a metadata attribute: dataclasses (an ``Outcome``), numpy arrays and scalars too."""
    return json.dumps(_plain(value), sort_keys=True)


def _plain(value: object) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if hasattr(value, "model_dump"):
        return _plain(value.model_dump(mode="json"))
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if hasattr(value, "value") and hasattr(value, "name") and type(value).__module__ != "builtins":
        return _plain(value.value)  # enums
    return value
