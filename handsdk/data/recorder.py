"""The recorder: episodes from any rig (MuJoCo, hardware, replay) into a folder of HDF5 files.

>>> from handsdk.data import Recorder                                  # doctest: +SKIP
>>> with Recorder(rig, "runs/twist") as recorder:                       # doctest: +SKIP
...     with recorder.episode(task="twist", task_parameter=-1.0, controller="cnn") as ep:
...         for _ in range(400):
...             obs = rig.observe()
...             ep.record(obs, rig.hand.command(skill.step(obs)))
...             rig.tick()
...         ep.outcome = outcome        # any dataclass or mapping; stored as JSON

Frame ``k`` is the observation taken before action ``k``; the action is what ``Hand.command()``
returned (the target sent after safety). Each device's samples are stored at their own rate:
a sample whose timestamp has not changed since the previous step is not stored again.
This module reads devices only through the interfaces; it imports no backend.
"""

from __future__ import annotations

import logging
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any, Self

import numpy as np
from tqdm import tqdm

from handsdk.data.errors import RecordingError, StorageError
from handsdk.data.schema import (
    FINISHED_SUFFIX,
    PARTIAL_SUFFIX,
    STATUS_ABORTED,
    STATUS_COMPLETE,
    layout_to_dict,
    sample_fields,
    stream_path,
    to_json,
)
from handsdk.data.writer import EpisodeWriter, StreamLayout, check_flush_interval
from handsdk.interfaces import (
    ConfigurationError,
    Hand,
    JointTarget,
    Observation,
    Stage,
    StageState,
    TactileArray,
    TactileCamera,
)

if TYPE_CHECKING:
    from handsdk.rig import Rig

logger = logging.getLogger(__name__)

Policy = Callable[[Observation], JointTarget]
COMPRESSED_ROLES = ("tactile", "camera")  # the bulk of an episode: taxel frames, images


def check_step_count(n_steps: int) -> int:
    """``n_steps`` if an episode can have that many steps.

    Raises:
        ConfigurationError: fewer than one, or not a whole number.
    """
    if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
        raise ConfigurationError(f"an episode needs at least one step, not {n_steps!r}")
    return int(n_steps)


def check_lengths(episodes: int, steps: int | None, seconds: float | None, flush_every_s: float) -> None:
    """Refuse, before any rig starts, a recording that would write nothing or never flush
    (``handsdk record --episodes/--steps/--seconds/--flush-every-s``).

    Raises:
        ConfigurationError: naming the option.
    """
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ConfigurationError(f"--episodes must be at least 1, not {episodes!r}")
    if steps is not None and steps < 1:
        raise ConfigurationError(f"--steps must be at least 1, not {steps}")
    if steps is None and (seconds is None or not np.isfinite(seconds) or seconds <= 0):
        raise ConfigurationError(f"--seconds must be a positive duration, not {seconds!r}")
    if not np.isfinite(flush_every_s) or flush_every_s <= 0:
        raise ConfigurationError(f"--flush-every-s must be a positive duration, not {flush_every_s!r}")


class Recorder:
    """Writes episodes of one rig into ``root`` (created if missing), one file per trial.

    Args:
        rig: the rig whose devices are recorded (any backend).
        root: the folder; episodes are numbered after the ones already there.
        flush_every_s: the most a crash can lose, s (of wall time or of episode time), a hard bound.
        record_stage: also store the stage's state at every step when the rig has a stage.
        record_cameras: also store each tactile camera's newest image at every step (each new
            frame once, at the camera's own rate).
        progress: show a tqdm bar per episode; None: only when stderr is a terminal.
        compression: compress taxel and image streams (deflate, see ``docs/data.md``).

    Raises:
        StorageError: ``root`` cannot be created or written.
        ConfigurationError: ``flush_every_s`` is not positive.
    """

    def __init__(
        self,
        rig: Rig,
        root: str | Path,
        *,
        flush_every_s: float = 1.0,
        record_stage: bool = True,
        record_cameras: bool = True,
        progress: bool | None = None,
        compression: bool = True,
    ) -> None:
        self.rig = rig
        self.root = Path(root)
        self.flush_every_s = check_flush_interval(flush_every_s)
        self.record_stage = record_stage
        self.record_cameras = record_cameras
        self.progress = sys.stderr.isatty() if progress is None else progress
        self.compression = compression
        self.finished: list[Path] = []
        self._current: EpisodeRecording | None = None
        try:
            self.root.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise StorageError(f"cannot create recording folder {self.root}: {err}") from err

    def next_path(self) -> Path:
        """The finished name of the next episode (``episode_000003.h5``)."""
        numbers = [-1]
        for p in list(self.root.glob(f"episode_*{FINISHED_SUFFIX}")):
            stem = p.name.removesuffix(PARTIAL_SUFFIX).removesuffix(FINISHED_SUFFIX)
            digits = stem.removeprefix("episode_")
            if digits.isdigit():
                numbers.append(int(digits))
        return self.root / f"episode_{max(numbers) + 1:06d}{FINISHED_SUFFIX}"

    def episode(
        self,
        *,
        task: str = "",
        task_parameter: float = 0.0,
        object: Any = None,
        stage_offset: Sequence[float] | None = None,
        controller: str = "",
        expected_steps: int | None = None,
        **extra: Any,
    ) -> EpisodeRecording:
        """Start one trial. Metadata values may be dataclasses or mappings (stored as JSON).

        Args:
            task: e.g. ``"twist"``.
            task_parameter: seed 002's task input (twist -1, push +1).
            object: what is held (a ``ObjectConfig``, a mapping ...); by default the object of
                the rig's simulated world (``rig.scene_object``), if it has one.
            stage_offset: (3,) m, where the stage put the object relative to the nominal grasp.
            controller: which skill or controller produced the actions.
            expected_steps: for the progress bar only.
            extra: more metadata, each stored as a JSON attribute.

        Raises:
            RecordingError: an episode is being recorded already.
        """
        if self._current is not None and not self._current.is_closed:
            raise RecordingError("an episode is already being recorded; finish it first")
        if object is None or object == {}:
            object = self.rig.scene_object or {}
        attrs = {
            "task": task,
            "task_parameter": float(task_parameter),
            "object": to_json(object),
            "stage_offset": to_json(list(stage_offset) if stage_offset is not None else [0.0, 0.0, 0.0]),
            "controller": controller,
            **{k: to_json(v) for k, v in extra.items()},
        }
        self._current = EpisodeRecording(self, attrs, expected_steps)
        return self._current

    def run_episode(self, policy: Policy, n_steps: int, **metadata: Any) -> Path:
        """Observe, command, record and tick ``n_steps`` times; returns the finished file.

        Raises:
            ConfigurationError: ``n_steps`` is not a positive whole number.
        """
        check_step_count(n_steps)
        with self.episode(expected_steps=n_steps, **metadata) as ep:
            for _ in range(n_steps):
                obs = self.rig.observe()
                ep.record(obs, self.rig.hand.command(policy(obs)))
                self.rig.tick()
        if ep.path is None:
            raise RecordingError(f"episode of {n_steps} steps left no file")
        return ep.path

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        if self._current is not None and not self._current.is_closed:
            self._current.__exit__(exc_type, exc, tb)


class EpisodeRecording:
    """One trial being written; use it as a context manager (see :class:`Recorder`)."""

    def __init__(self, recorder: Recorder, attrs: dict[str, Any], expected_steps: int | None) -> None:
        self._recorder = recorder
        self._attrs = attrs
        self._expected = expected_steps
        self._writer: EpisodeWriter | None = None
        self._last_time: dict[str, float] = {}
        self._last_row: dict[str, int] = {}
        self._bar: tqdm[Any] | None = None
        self.outcome: Any = None
        self.path: Path | None = None
        self.is_closed = False

    # -- recording --------------------------------------------------------------------------
    def record(self, observation: Observation, action: JointTarget | None) -> int:
        """Store the observation seen before ``action`` and the action sent; returns the step.

        Raises:
            StorageError: the file could not be written (what was flushed stays readable).
        """
        samples = self._samples(observation)
        if self._writer is None:
            self._writer = self._open(samples)
        indices: dict[str, int] = {}
        for path, sample in samples.items():
            stamp = float(sample.timestamp)  # type: ignore[attr-defined]
            if self._last_time.get(path) != stamp:
                self._last_row[path] = self._writer.append_sample(path, stamp, sample_fields(sample))
                self._last_time[path] = stamp
            indices[path] = self._last_row[path]
        k = self._writer.append_step(
            observation.time,
            None if action is None else action.positions,
            0.0 if action is None else action.timestamp,
            indices,
        )
        if self._bar is not None:
            self._bar.update(1)
        return k

    @property
    def n_steps(self) -> int:
        return 0 if self._writer is None else self._writer.n_steps

    def _samples(self, observation: Observation) -> dict[str, object]:
        samples: dict[str, object] = {"hand": observation.hand}
        for name, frame in observation.tactile.items():
            samples[stream_path("tactile", name)] = frame
        for name, wrench in observation.wrenches.items():
            samples[stream_path("force_torque", name)] = wrench
        stage = self._stage()
        if stage is not None:
            samples["stage"] = stage.read()
        if self._recorder.record_cameras:
            for name, camera in self._recorder.rig.cameras.items():
                samples[stream_path("camera", name)] = camera.read()
        return samples

    def _stage(self) -> Stage | None:
        if not self._recorder.record_stage:
            return None
        for dev in self._recorder.rig.devices():
            if isinstance(dev, Stage):
                return dev
        return None

    def _open(self, samples: Mapping[str, object]) -> EpisodeWriter:
        rig = self._recorder.rig
        devices = {stream_path(dev.role, dev.name if dev.role not in ("hand", "stage") else ""): dev
                   for dev in rig.devices()}
        layouts: dict[str, StreamLayout] = {}
        for path, sample in samples.items():
            dev = devices.get(path)
            attrs: dict[str, Any] = {"path": path}
            if dev is not None:
                attrs.update(role=dev.role, name=dev.name, backend=dev.backend)
                if isinstance(dev, TactileArray):
                    attrs["layout"] = to_json(layout_to_dict(dev.layout))
                if isinstance(dev, TactileCamera):
                    attrs["camera"] = to_json(_camera_meta(dev))
            elif isinstance(sample, StageState):
                attrs.update(role="stage")
            layouts[path] = StreamLayout(
                {k: np.asarray(v) for k, v in sample_fields(sample).items()}, attrs,
                compress=path.split("/")[0] in COMPRESSED_ROLES,
            )
        hand = rig.hand
        attrs = {**self._attrs, **_rig_attrs(rig, hand, devices), "started_unix": time.time()}
        writer = EpisodeWriter(
            self._recorder.next_path(), attrs, layouts, (hand.spec.n_joints,),
            flush_every_s=self._recorder.flush_every_s, compression=self._recorder.compression,
            step_period_s=float(rig.period),
        )
        self.path = writer.path
        if self._recorder.progress:
            self._bar = tqdm(total=self._expected, desc=writer.final_path.name, unit="step",
                             leave=False)
        return writer

    def open(self) -> None:
        """Create the file now, from one observation of the rig (``with`` does this), so that the
        first recorded step does not pay for it inside a real-time loop."""
        if self._writer is None:
            self._writer = self._open(self._samples(self._recorder.rig.observe()))

    # -- ending -----------------------------------------------------------------------------
    def __enter__(self) -> Self:
        self.open()
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        if self.is_closed:
            return
        if exc is not None and isinstance(exc, StorageError):
            self._close(None)  # the writer is broken; keep the partial file as it is
            return
        status = STATUS_COMPLETE if exc is None else STATUS_ABORTED
        self._close(status, None if exc is None else f"{type(exc).__name__}: {exc}")

    def _close(self, status: str | None, error: str | None = None) -> None:
        self.is_closed = True
        if self._bar is not None:
            self._bar.close()
        if self._writer is None:
            return
        if status is None:
            self._writer.close()
            return
        outcome = self.outcome if self.outcome is not None else {}
        final = {
            "outcome": to_json(outcome),
            "finished_unix": time.time(),
            "n_steps": self._writer.n_steps,
        }
        if error is not None:
            final["error"] = error
        self.path = self._writer.finish(final, status)
        self._recorder.finished.append(self.path)


def _camera_meta(camera: TactileCamera) -> dict[str, Any]:
    spec = camera.spec
    return {
        "stream_mode": camera.stream_mode.name,
        "stream_modes": [{"name": m.name, "width": m.width, "height": m.height, "fps": m.fps}
                         for m in spec.stream_modes],
        "led_max": spec.led_max,
        "led_intensity": list(camera.led_intensity),
    }


def _rig_attrs(rig: Rig, hand: Hand, devices: Mapping[str, Any]) -> dict[str, Any]:
    spec = hand.spec
    hand_meta = {
        "model": spec.name,
        "joint_names": list(spec.joint_names),
        "lower": spec.lower.tolist(),
        "upper": spec.upper.tolist(),
        "torque_limits": spec.torque_limits.tolist(),
        "max_step": spec.max_step,
        "active_joints": list(spec.active_joints),
    }
    if spec.transmission is not None:  # motors and joints differ: the coupling and springs too
        hand_meta["transmission"] = spec.transmission.to_dict()
    attrs: dict[str, Any] = {
        "rig_name": rig.config.name,
        "rig_config": to_json(rig.config),
        "control_period": float(rig.period),
        "devices": to_json([
            {"role": d.role, "name": d.name, "backend": d.backend, "stream": p}
            for p, d in devices.items()
        ]),
        "hand": to_json(hand_meta),
    }
    stage = devices.get("stage")
    if isinstance(stage, Stage):
        s = stage.spec
        attrs["stage"] = to_json({"lower": s.lower, "upper": s.upper, "resolution": s.resolution,
                                  "max_speed": s.max_speed})
    return attrs
