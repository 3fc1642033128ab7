"""Timestamped samples and commands that flow between layers.

Frozen dataclasses with numpy arrays inside. Every sample carries ``timestamp`` (s, on the clock
of the rig that produced it), ``source`` (which device) and ``age`` (s between the sample's
timestamp and the moment it was handed to the caller; filled in by the interface's ``read()``).
Units are SI (m, rad, N, N*m, s) unless a name says otherwise (``counts``).

This module imports nothing from drivers/, sim/ or replay/: the recorder and replay depend only
on it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TypeVar

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
SampleT = TypeVar("SampleT")


def _frozen(array: npt.ArrayLike, dtype: type = np.float64) -> FloatArray:
    """``array`` as a read-only array of its own: a copy, unless it is one already (read-only, of
    ``dtype``, and not a view of memory another array may write), which is shared as it is."""
    if type(array) is np.ndarray and array.dtype == dtype and not array.flags.writeable:
        base = array.base
        if base is None or (isinstance(base, np.ndarray) and not base.flags.writeable and base.base is None):
            return array
    out: FloatArray = np.array(array, dtype=dtype, copy=True)
    out.setflags(write=False)
    return out


def stamped(sample: SampleT, now: float) -> SampleT:
    """A copy of ``sample`` with its ``age`` set: what ``read()`` hands to its caller.

    Returned samples never change: a backend may cache the sample it serves and read it again,
    so the age goes on a shallow copy of its own. The copy shares the (read-only) arrays, so it
    costs no array copy on the hot path.
    """
    cls = type(sample)
    names = _FIELDS.get(cls)
    if names is None:
        names = _FIELDS[cls] = tuple(f.name for f in dataclasses.fields(cls))  # type: ignore[arg-type]
    # What copy.copy does, without its reduce protocol: a tenth of the time, on every read.
    fresh = object.__new__(cls)
    for name in names:
        object.__setattr__(fresh, name, getattr(sample, name))
    object.__setattr__(fresh, "age", max(0.0, now - fresh.timestamp))  # type: ignore[attr-defined]
    return fresh


_FIELDS: dict[type, tuple[str, ...]] = {}  # stamped(): each sample class's fields, looked up once


@dataclass(frozen=True, slots=True)
class JointTarget:
    """Desired joint positions for a whole hand.

    Args:
        positions: (n_joints,) rad, in the hand's joint order (``HandSpec.joint_names``).
        timestamp: s, when the target was made (0 if unknown).

    >>> JointTarget([0.0] * 16).positions.shape
    (16,)
    """

    positions: FloatArray
    timestamp: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "positions", _frozen(self.positions))


@dataclass(frozen=True, slots=True)
class HandState:
    """One reading of a hand's joints.

    Attributes:
        positions: (n_joints,) rad.
        velocities: (n_joints,) rad/s.
        torques: (n_joints,) N*m applied, or None where the hand cannot report them.
        spring_displacements: (n_springs,) rad, where the hand has series springs
            (``HandSpec.transmission``): driven angle minus joint angle; else None.
        joint_angles: (transmission.n_joints,) rad, where motors and joints differ: the motor
            angles through the coupling, minus the spring displacements; else None (the
            positions are the joints). ``HandSpec.joint_angles(state)`` serves both.
    """

    timestamp: float
    source: str
    positions: FloatArray
    velocities: FloatArray
    torques: FloatArray | None = None
    age: float = 0.0
    spring_displacements: FloatArray | None = None
    joint_angles: FloatArray | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "positions", _frozen(self.positions))
        object.__setattr__(self, "velocities", _frozen(self.velocities))
        for optional in ("torques", "spring_displacements", "joint_angles"):
            if getattr(self, optional) is not None:
                object.__setattr__(self, optional, _frozen(getattr(self, optional)))


@dataclass(frozen=True, slots=True)
class TactileFrame:
    """One reading of a tactile array.

    Attributes:
        counts: (n_taxels, 3) raw sensor counts as the device reports them (x, y shear, z normal,
            in the taxel's own frame), before tare.
        forces: (n_taxels, 3) N in the taxel's frame (x, y shear, z normal, z >= 0 pressing),
            after tare and calibration.
        layout: name of the :class:`~handsdk.interfaces.layout.TactileLayout` the rows follow.
        device_time: s, the device's own timestamp of the reading (xela_server's ``time``), on
            the device's clock, or None where the device sends none; ``timestamp`` is when it
            arrived, on the rig's clock.
    """

    timestamp: float
    source: str
    counts: FloatArray
    forces: FloatArray
    layout: str
    age: float = 0.0
    device_time: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "counts", _frozen(self.counts))
        object.__setattr__(self, "forces", _frozen(self.forces))


@dataclass(frozen=True, slots=True)
class Wrench:
    """One reading of a 6-axis force/torque sensor.

    Attributes:
        force: (3,) N, in ``frame``.
        torque: (3,) N*m, in ``frame``.
        frame: name of the sensor frame the vectors are expressed in.
    """

    timestamp: float
    source: str
    force: FloatArray
    torque: FloatArray
    frame: str = "sensor"
    age: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "force", _frozen(self.force))
        object.__setattr__(self, "torque", _frozen(self.torque))

    @property
    def vector(self) -> FloatArray:
        """(6,) [fx, fy, fz, tx, ty, tz]."""
        return np.concatenate([self.force, self.torque])


@dataclass(frozen=True, slots=True)
class StageState:
    """Where a positioning stage is.

    Attributes:
        position: (3,) m, x y z in the stage's frame, from its home.
        is_idle: no move in progress.
        is_homed: the stage knows its position (homed since power-up).
    """

    timestamp: float
    source: str
    position: FloatArray
    is_idle: bool
    is_homed: bool
    age: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _frozen(self.position))


@dataclass(frozen=True, slots=True)
class CameraImage:
    """One frame of a tactile camera.

    Attributes:
        image: (height, width, 3) uint8 RGB.
        stream_mode: name of the stream mode it was captured in (e.g. ``"QVGA_60"``).
        frame_number: the source's running frame count (dropped frames leave gaps; -1 unknown).
    """

    timestamp: float
    source: str
    image: npt.NDArray[np.uint8]
    stream_mode: str
    age: float = 0.0
    frame_number: int = -1

    def __post_init__(self) -> None:
        object.__setattr__(self, "image", _frozen(self.image, dtype=np.uint8))


@dataclass(frozen=True, slots=True)
class Observation:
    """Everything a skill sees at one control step, gathered by the rig.

    Attributes:
        time: s, rig time of the observation.
        hand: the hand's newest state.
        tactile: tactile frames by array name (``"index"``, ``"thumb"``).
        wrenches: F/T readings by sensor name (``"index"``, ``"thumb"``).
    """

    time: float
    hand: HandState
    tactile: Mapping[str, TactileFrame] = field(default_factory=dict)
    wrenches: Mapping[str, Wrench] = field(default_factory=dict)
