"""Replay backends: a recorded episode served through the ordinary interfaces.

Configured like any backend (``backend: replay`` plus the episode's path)::

    {"backend": "replay", "hand": {"episode": "runs/episode_000000.h5"},
     "tactile": {"index": {"episode": "runs/episode_000000.h5"}}, ...}

Every device of the rig shares one :class:`~handsdk.replay.source.ReplaySource` and its
:class:`~handsdk.replay.timebase.ReplayTimebase`, which becomes the rig's timebase: ``rig.tick()``
steps through the recorded timestamps. Reads return what was recorded at the current step.
Commands sent to a replay hand or stage move nothing; they are logged (``commands``) so they can
be compared with the recorded actions (:meth:`ReplayHand.compare_with_recorded`). With
``follow_commands: true`` a replay hand or stage instead reports its last command once it has one
(the hand at its target, the stage at its goal, homed and idle), over the recording's time: for
running command-side code, and the motion checks of the conformance kit, against a recording.

This module reads episodes only through :mod:`handsdk.data.episode`.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from typing import Any, ClassVar, Self

import numpy as np
import numpy.typing as npt
from pydantic import Field

from handsdk.backends import RigResources
from handsdk.config import DeviceConfig
from handsdk.data.episode import Episode
from handsdk.interfaces import (
    ForceTorque,
    Hand,
    HandSpec,
    HandState,
    JointTarget,
    RawTactile,
    Stage,
    StageSpec,
    StageState,
    StreamMode,
    TactileArray,
    TactileCamera,
    Wrench,
)
from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.samples import CameraImage
from handsdk.interfaces.specs import CameraSpec, Transmission, frozen_array
from handsdk.replay.source import ReplaySource
from handsdk.replay.timebase import ReplayTimebase


class ReplayConfig(DeviceConfig):
    """Where a replay device takes its samples from."""

    backend: str = "replay"
    episode: str = Field(description="path of the recorded episode file (.h5 or .partial.h5)")
    stream: str | None = Field(
        None, description="stream to serve (e.g. 'tactile/index'); default: this device's role/name"
    )
    follow_commands: bool = Field(
        False, description="hand and stage: report the last command instead of the recording once "
        "one was sent (a recording cannot obey new commands; this stands in for a device that does)"
    )


def _stream_of(role: str, name: str, config: ReplayConfig) -> str:
    if config.stream is not None:
        return config.stream
    return role if role in ("hand", "stage") else f"{role}/{name}"


class _ReplayDevice:
    """What every replay backend shares: its source and the stream it serves."""

    Config: ClassVar[type[ReplayConfig]] = ReplayConfig
    role: ClassVar[str]
    backend: ClassVar[str] = "replay"
    _source: ReplaySource
    _stream_path: str
    follow_commands: bool = False

    @classmethod
    def from_config(cls, name: str, config: ReplayConfig, resources: RigResources) -> Self:
        source = ReplaySource.shared(config.episode, resources)
        device = cls(name, source, _stream_of(cls.role, name, config))  # type: ignore[call-arg]
        device.follow_commands = config.follow_commands
        return device

    @property
    def episode(self) -> Episode:
        """The recorded episode this device serves."""
        return self._source.episode

    @property
    def timebase(self) -> ReplayTimebase:
        """The recorded time this device follows (the rig's timebase)."""
        return self._source.timebase

    def _current(self) -> tuple[float, dict[str, Any]]:
        return self._source.fields(self._source.stream(self._stream_path, f"{self.role} {self._stream_path}"))


@dataclass(frozen=True)
class ActionComparison:
    """Commands sent to a replay hand against the actions recorded at the same steps.

    Attributes:
        steps: (n,) recorded step of each compared command.
        error: (n, n_joints) rad, sent minus recorded.
        max_abs_error: rad, over every joint and step (0 when nothing was compared).
    """

    steps: npt.NDArray[np.int64]
    error: npt.NDArray[np.float64]

    @property
    def max_abs_error(self) -> float:
        return float(np.max(np.abs(self.error))) if self.error.size else 0.0


class ReplayHand(_ReplayDevice, Hand):
    """A hand that reports the recorded joints and logs the targets it is sent.

    ``commands`` holds ``(step, target)`` for every target that passed the safety layer; the
    step is -1 for targets sent after the recording ended.
    """

    def __init__(self, name: str, source: ReplaySource, stream: str = "hand") -> None:
        meta = source.episode.attrs.get("hand")
        if not isinstance(meta, dict):
            raise ConfigurationError(f"episode {source.episode.path.name} has no hand metadata")
        spec = HandSpec(
            name=str(meta["model"]),
            joint_names=tuple(meta["joint_names"]),
            lower=frozen_array(meta["lower"]),
            upper=frozen_array(meta["upper"]),
            torque_limits=frozen_array(meta["torque_limits"]),
            max_step=float(meta["max_step"]),
            active_joints=tuple(meta.get("active_joints", ())),
            transmission=Transmission.from_dict(meta["transmission"]) if "transmission" in meta else None,
        )
        super().__init__(name, spec, clock=source.timebase)
        self._source, self._stream_path = source, stream
        source.stream(stream, self.label)  # fail at construction, not at the first read
        self.commands: list[tuple[int, JointTarget]] = []

    def _read(self) -> HandState:
        if self.follow_commands and self.last_sent is not None:
            q = self.last_sent.positions
            relaxed = np.zeros(self.spec.n_springs) if self.spec.transmission is not None else None
            return HandState(self.clock.now(), self.name, q, np.zeros_like(q), spring_displacements=relaxed)
        t, f = self._current()
        return HandState(t, self.name, f["positions"], f["velocities"], f.get("torques"),
                         spring_displacements=f.get("spring_displacements"), joint_angles=f.get("joint_angles"))

    def _send(self, target: JointTarget) -> JointTarget:
        tb = self._source.timebase
        self.commands.append((-1 if tb.is_finished else tb.step, target))
        return target

    def compare_with_recorded(self) -> ActionComparison:
        """Each logged command against the recorded action of its step."""
        steps = self._source.episode.steps
        rows = [(k, t.positions - steps.action[k]) for k, t in self.commands
                if k >= 0 and steps.has_action[k]]
        n = self.spec.n_joints
        return ActionComparison(
            np.array([k for k, _ in rows], dtype=np.int64),
            np.array([e for _, e in rows]).reshape(-1, n),
        )


class ReplayTactileArray(_ReplayDevice, TactileArray):
    """A tactile array serving recorded counts and the forces computed when recording."""

    def __init__(self, name: str, source: ReplaySource, stream: str | None = None) -> None:
        path = stream or f"tactile/{name}"
        recorded = source.stream(path, f"tactile {name!r} (replay)")
        super().__init__(name, recorded.layout, clock=source.timebase)
        self._source, self._stream_path = source, path
        self._recorded_calibration = True

    def tare(self, n_samples: int = 20) -> npt.NDArray[np.float64]:
        """A new baseline from the recorded counts; forces are then computed from counts with it
        (before any tare, the forces served are those computed while recording)."""
        baseline = super().tare(n_samples)
        self._recorded_calibration = False
        return baseline

    def _read(self) -> RawTactile:
        t, f = self._current()
        return RawTactile(t, f["counts"], f["forces"] if self._recorded_calibration else None)


class ReplayForceTorque(_ReplayDevice, ForceTorque):
    """An F/T sensor serving the recorded wrenches (N, N*m in the sensor frame)."""

    def __init__(self, name: str, source: ReplaySource, stream: str | None = None) -> None:
        super().__init__(name, clock=source.timebase)
        self._source, self._stream_path = source, stream or f"force_torque/{name}"
        source.stream(self._stream_path, self.label)

    def _read(self) -> Wrench:
        t, f = self._current()
        return Wrench(t, self.name, f["force"], f["torque"])


class ReplayStage(_ReplayDevice, Stage):
    """A stage reporting the recorded positions; moves are logged, and waiting lets recorded
    time pass (as waiting in MuJoCo steps the world)."""

    def __init__(self, name: str, source: ReplaySource, stream: str = "stage") -> None:
        meta = source.episode.attrs.get("stage")
        if isinstance(meta, str):
            meta = json.loads(meta)
        if not isinstance(meta, dict):
            meta = {"lower": [-np.inf] * 3, "upper": [np.inf] * 3, "resolution": 1e-6, "max_speed": 0.01}
        spec = StageSpec(frozen_array(meta["lower"]), frozen_array(meta["upper"]),
                         float(meta["resolution"]), float(meta["max_speed"]))
        super().__init__(name, spec, clock=source.timebase)
        self._source, self._stream_path = source, stream
        source.stream(stream, self.label)
        self.commands: list[tuple[int, str, npt.NDArray[np.float64] | None]] = []
        self._followed: StageState | None = None

    def _state_now(self) -> StageState:
        if self.follow_commands and self._followed is not None:
            return dataclasses.replace(self._followed, timestamp=self.clock.now())
        t, f = self._current()
        return StageState(t, self.name, f["position"], bool(f["is_idle"]), bool(f["is_homed"]))

    def _home(self) -> None:
        self.commands.append((self._source.timebase.step, "home", None))
        home = np.clip(np.zeros(3), self.spec.lower, self.spec.upper)
        self._followed = StageState(self.clock.now(), self.name, home, True, True)

    def _move_to(self, position: npt.NDArray[np.float64]) -> None:
        self.commands.append((self._source.timebase.step, "move_to", np.array(position)))
        homed = self._followed.is_homed if self._followed is not None else self._state_now().is_homed
        self._followed = StageState(self.clock.now(), self.name, np.array(position), True, homed)

    def _stop(self) -> None:
        self.commands.append((self._source.timebase.step, "stop", None))

    def _confirm(self, target: npt.NDArray[np.float64] | None) -> None:
        if self.follow_commands:  # a recording goes where it went: nothing to confirm otherwise
            super()._confirm(target)

    def _wait(self, seconds: float) -> None:
        self._source.timebase.advance(seconds)


class ReplayTactileCamera(_ReplayDevice, TactileCamera):
    """A tactile camera serving the recorded images at their own rate.

    The recorded stream mode is the only one it can serve; asking for another, or for new LED
    intensities, is logged in ``commands`` and changes nothing in the images (a mode of another
    resolution is refused: the recorded frames could not have its shape).
    """

    def __init__(self, name: str, source: ReplaySource, stream: str | None = None) -> None:
        path = stream or f"camera/{name}"
        recorded = source.stream(path, f"camera {name!r} (replay)")
        meta = recorded.attrs.get("camera")
        meta = json.loads(meta) if isinstance(meta, str) else meta
        if not isinstance(meta, dict):
            raise ConfigurationError(f"camera stream {path!r} has no camera metadata")
        modes = tuple(StreamMode(m["name"], m["width"], m["height"], m["fps"]) for m in meta["stream_modes"])
        spec = CameraSpec(modes, led_max=int(meta["led_max"]), default_mode=str(meta["stream_mode"]))
        mode = spec.mode(spec.default_mode)
        vendor = tuple(recorded.fields["image"].shape[1:3]) == (mode.width, mode.height)  # stored upright
        super().__init__(name, spec, clock=source.timebase, orientation="vendor" if vendor else "raw")
        self._source, self._stream_path = source, path
        self._led = tuple(meta.get("led_intensity", self._led))
        self.commands: list[tuple[int, str, object]] = []

    def _read(self) -> CameraImage:
        stream = self._source.stream(self._stream_path, self.label)
        row = self._source.row(stream)  # each recorded frame once: its row is its number
        t, f = self._source.fields(stream)
        return CameraImage(t, self.name, f["image"], self.spec.default_mode, frame_number=row)

    def _set_stream_mode(self, mode: StreamMode) -> None:
        self.commands.append((self._source.timebase.step, "set_stream_mode", mode.name))
        if (mode.width, mode.height) != (self.stream_mode.width, self.stream_mode.height):
            raise ConfigurationError(f"{self.label} replays {self.stream_mode.name} frames; it cannot "
                                     f"serve {mode.name}")

    def _set_led_intensity(self, rgb: tuple[int, int, int]) -> None:
        self.commands.append((self._source.timebase.step, "set_led_intensity", rgb))


def replay_rig_config(episode_path: str, name: str | None = None) -> dict[str, Any]:
    """A rig configuration serving every stream of a recorded episode through replay backends."""
    episode = Episode.open(episode_path).require_steps("replay")
    cfg: dict[str, Any] = {
        "name": name or f"replay:{episode.path.name}",
        "backend": "replay",
        "control_period": float(episode.attrs.get("control_period", 0.01)),
        "tactile": {},
        "force_torque": {},
        "camera": {},
    }
    for path in episode.streams:
        role, _, dev = path.partition("/")
        if role in ("hand", "stage"):
            cfg[role] = {"episode": str(episode_path)}
        elif role in ("tactile", "force_torque", "camera"):
            cfg[role][dev] = {"episode": str(episode_path)}
    return cfg
