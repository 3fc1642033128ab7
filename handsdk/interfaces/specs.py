"""Static descriptions of devices, known before connecting (the role Gymnasium's spaces play).

The recorder builds its schema from these; the conformance kit checks samples against them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
import numpy.typing as npt

from handsdk.interfaces.errors import ConfigurationError, ProtocolError
from handsdk.interfaces.samples import FloatArray, HandState


@dataclass(frozen=True)
class Spring:
    """A passive spring in series between a joint and the motor that drives it.

    Its displacement is ``driven - joint`` (rad): positive when the joint lags behind what its
    motor drives it to, as a flexing finger pressed against an object does.

    Attributes:
        joint: index into :attr:`Transmission.joint_names` of the joint behind the spring.
        stiffness: N*m/rad.
        lower, upper: rad, the displacement's mechanical range.
    """

    joint: int
    stiffness: float
    lower: float
    upper: float


@dataclass(frozen=True)
class Transmission:
    """How a hand's joints follow from its motors, for hands whose motors and joints differ.

    Joint ``j`` is driven to ``ratio[j] * motor[drive[j]]``; where a spring sits in series, the
    joint is that minus the spring's displacement. Joints that share a motor are coupled (the
    TWENDY-ONE's DIP follows its PIP).

    Attributes:
        joint_names: (n_joints,) every joint, in the order of ``HandState.joint_angles``.
        drive: (n_joints,) the index of the motor that drives each joint.
        ratio: (n_joints,) joint rad per motor rad.
        lower, upper: (n_joints,) rad, joint limits.
        springs: in the order of ``HandState.spring_displacements``.
    """

    joint_names: tuple[str, ...]
    drive: tuple[int, ...]
    ratio: FloatArray
    lower: FloatArray
    upper: FloatArray
    springs: tuple[Spring, ...] = ()

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    @property
    def n_springs(self) -> int:
        return len(self.springs)

    @property
    def spring_joints(self) -> tuple[int, ...]:
        return tuple(s.joint for s in self.springs)

    @cached_property
    def _drive_index(self) -> npt.NDArray[np.intp]:
        return np.array(self.drive, dtype=np.intp)

    @cached_property
    def _spring_index(self) -> npt.NDArray[np.intp]:
        return np.array(self.spring_joints, dtype=np.intp)

    def coupled(self) -> tuple[tuple[int, ...], ...]:
        """Groups of two or more joints driven by one motor."""
        groups: dict[int, list[int]] = {}
        for j, m in enumerate(self.drive):
            groups.setdefault(m, []).append(j)
        return tuple(tuple(g) for g in groups.values() if len(g) > 1)

    def driven_angles(self, motors: FloatArray) -> FloatArray:
        """(n_joints,) rad: where the motors drive each joint, before any spring gives."""
        return np.asarray(self.ratio * np.asarray(motors, dtype=np.float64)[self._drive_index], dtype=np.float64)

    def joint_angles(self, motors: FloatArray, displacements: FloatArray) -> FloatArray:
        """(n_joints,) rad: the joints, the motor angles minus the spring displacements."""
        joints = self.driven_angles(motors)
        if self.springs:
            joints[self._spring_index] -= np.asarray(displacements, dtype=np.float64)
        return joints

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready, for an episode's metadata (:meth:`from_dict` rebuilds it)."""
        return {"joint_names": list(self.joint_names), "drive": list(self.drive),
                "ratio": self.ratio.tolist(), "lower": self.lower.tolist(), "upper": self.upper.tolist(),
                "springs": [{"joint": s.joint, "stiffness": s.stiffness, "lower": s.lower, "upper": s.upper}
                            for s in self.springs]}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Transmission:
        try:
            return cls(tuple(data["joint_names"]), tuple(int(m) for m in data["drive"]),
                       frozen_array(data["ratio"]), frozen_array(data["lower"]), frozen_array(data["upper"]),
                       tuple(Spring(int(s["joint"]), float(s["stiffness"]), float(s["lower"]), float(s["upper"]))
                             for s in data.get("springs", ())))
        except (KeyError, TypeError, ValueError) as err:
            raise ConfigurationError(f"invalid transmission description: {err!r}") from err


@dataclass(frozen=True)
class HandSpec:
    """Names and limits of what a hand is commanded in, and how its joints follow.

    ``joint_names``, ``lower``, ``upper`` and ``torque_limits`` describe the commanded
    coordinates: every ``JointTarget`` and ``HandState.positions``. On a hand whose motors are its
    joints (the Allegro: 16 and 16) they are the joints and ``transmission`` is None. On a hand
    with coupled joints or series springs (the TWENDY-ONE: 13 motors, 16 joints) they are the
    motors, and ``transmission`` says how the joints follow; its states also carry spring
    displacements and joint angles (:meth:`joint_angles`).

    Attributes:
        name: model name, e.g. ``"allegro_v4_right"``.
        joint_names: in the order of every positions array (the motors where they differ).
        lower, upper: (n_joints,) rad, limits of the commanded coordinates.
        torque_limits: (n_joints,) N*m, the most torque the controller applies.
        max_step: rad, the largest change of target per control cycle the safety layer lets through.
        active_joints: indices of the coordinates a task moves (the others hold their park posture).
        transmission: joints, coupling and springs, where the joints are not the motors.
        max_speed: rad/s, the fastest a target may move between commands (the safety layer's
            rate limit; ``max_step`` caps one command after a pause). None: ``max_step`` per 10 ms.
    """

    name: str
    joint_names: tuple[str, ...]
    lower: FloatArray
    upper: FloatArray
    torque_limits: FloatArray
    max_step: float
    active_joints: tuple[int, ...] = ()
    transmission: Transmission | None = None
    max_speed: float | None = None

    def __post_init__(self) -> None:
        t = self.transmission
        if t is None:
            return
        n = len(self.joint_names)
        if any(not 0 <= m < n for m in t.drive) or len(t.drive) != t.n_joints:
            raise ConfigurationError(f"{self.name}: transmission drives must name one of {n} motors per joint")
        if any(not 0 <= s.joint < t.n_joints for s in t.springs):
            raise ConfigurationError(f"{self.name}: a spring names a joint outside 0..{t.n_joints - 1}")

    @property
    def n_joints(self) -> int:
        """How many commanded coordinates (the motors, where motors and joints differ)."""
        return len(self.joint_names)

    @property
    def motor_names(self) -> tuple[str, ...]:
        return self.joint_names

    @property
    def n_motors(self) -> int:
        return len(self.joint_names)

    @property
    def n_springs(self) -> int:
        return 0 if self.transmission is None else self.transmission.n_springs

    @property
    def all_joint_names(self) -> tuple[str, ...]:
        """Every joint, the motors' where they are the joints."""
        return self.joint_names if self.transmission is None else self.transmission.joint_names

    def spring_displacements(self, state: HandState) -> FloatArray:
        """(n_springs,) rad of a state: empty on a hand without springs."""
        if self.n_springs == 0:
            return np.zeros(0)
        if state.spring_displacements is None:
            raise ProtocolError(f"{self.name}: a state without the spring displacements its springs need")
        return state.spring_displacements

    def joint_angles(self, state: HandState) -> FloatArray:
        """The joints of a state: its ``joint_angles`` where motors and joints differ, else its
        positions. Code that needs joints, not motors, asks here and runs on every hand."""
        if self.transmission is None:
            return state.positions
        if state.joint_angles is not None:
            return state.joint_angles
        if state.spring_displacements is None:
            raise ProtocolError(f"{self.name}: a state without spring displacements has no joint angles")
        return self.transmission.joint_angles(state.positions, state.spring_displacements)


@dataclass(frozen=True)
class StageSpec:
    """Travel and resolution of a positioning stage.

    Attributes:
        lower, upper: (3,) m, soft travel limits in the stage's frame.
        resolution: m, smallest step the stage can make.
        max_speed: m/s.
    """

    lower: FloatArray
    upper: FloatArray
    resolution: float
    max_speed: float


@dataclass(frozen=True)
class StreamMode:
    """A tactile camera stream: resolution and frame rate (DIGIT: VGA 30/15, QVGA 60/30 fps)."""

    name: str
    width: int
    height: int
    fps: int


@dataclass(frozen=True)
class CameraSpec:
    """Stream modes and LED range of a tactile camera."""

    stream_modes: tuple[StreamMode, ...]
    led_max: int = 15
    default_mode: str = "QVGA_60"
    extra: dict[str, str] = field(default_factory=dict)

    def mode(self, name: str) -> StreamMode:
        for mode in self.stream_modes:
            if mode.name == name:
                return mode
        known = ", ".join(m.name for m in self.stream_modes)
        raise KeyError(f"unknown stream mode {name!r}; known: {known}")


def frozen_array(values: object) -> FloatArray:
    """A read-only float64 copy (for spec fields)."""
    out = np.array(values, dtype=np.float64)
    out.setflags(write=False)
    return out
