"""Static descriptions of devices, known before connecting (the role Gymnasium's spaces play).

The recorder builds its schema from these; the conformance kit checks samples against them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from handsdk.interfaces.samples import FloatArray


@dataclass(frozen=True)
class HandSpec:
    """Joint names and limits of a hand.

    Attributes:
        name: model name, e.g. ``"allegro_v4_right"``.
        joint_names: in the order of every positions array.
        lower, upper: (n_joints,) rad, joint limits.
        torque_limits: (n_joints,) N*m, the most torque the controller applies.
        max_step: rad, the largest change of target per control cycle the safety layer lets through.
        active_joints: indices of the joints a task moves (the others hold their park posture).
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
    max_speed: float | None = None

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)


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
