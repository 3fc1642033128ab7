"""Fake rigs on a stepped clock, whose signals move, for the data and replay tests."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np

from handsdk.backends import RigResources
from handsdk.config import RigConfig
from handsdk.data import Recorder
from handsdk.hands.allegro import HOME
from handsdk.interfaces import (
    CameraImage,
    CameraSpec,
    JointTarget,
    Observation,
    RawTactile,
    StreamMode,
    TactileCamera,
    Wrench,
)
from handsdk.interfaces.camera import DIGIT_STREAMS
from handsdk.rig import RealTimeTimebase, Rig
from handsdk.testing.fakes import FakeForceTorque, FakeHand, FakeStage, FakeTactileArray


class StepClock:
    """Time that moves only when the rig ticks (a stand-in for the simulated world)."""

    def __init__(self) -> None:
        self.t = 0.0

    def now(self) -> float:
        return self.t

    def tick(self, period: float) -> None:
        self.t = round(self.t + period, 9)


class PressedTactile(FakeTactileArray):
    """Counts that rise and fall with time, so forces are non-zero and vary."""

    def _read(self) -> RawTactile:
        t = self.clock.now()
        n = self.layout.n_taxels
        rest = np.tile(self.layout.rest_counts, (n, 1))
        load = np.outer(np.sin(2 * np.pi * t + np.arange(n) / n) ** 2, [200.0, -100.0, 4000.0])
        return RawTactile(t, rest + load)


class SlowForceTorque(FakeForceTorque):
    """A wrench that changes, sampled at half the control rate (a device at its own rate)."""

    def _read(self) -> Wrench:
        t = self.clock.now()
        t_sample = np.floor(t / 0.02 + 1e-9) * 0.02
        f = np.array([0.1, -0.2, 1.0]) * (1.0 + np.sin(t_sample))
        return Wrench(t_sample, self.name, f, f * 0.01)


class FakeDigit(TactileCamera):
    """A tactile camera at 30 fps (QVGA_30) whose image brightness follows time."""

    backend = "fake"

    def __init__(self, name: str = "digit", **kwargs: object) -> None:
        super().__init__(name, CameraSpec(DIGIT_STREAMS, default_mode="QVGA_30"), **kwargs)  # type: ignore[arg-type]

    def _read(self) -> CameraImage:
        t = np.floor(self.clock.now() * 30 + 1e-9) / 30
        mode = self.stream_mode
        image = np.full((mode.height, mode.width, 3), int(t * 100) % 256, np.uint8)
        return CameraImage(t, self.name, image, mode.name)

    def _set_stream_mode(self, mode: StreamMode) -> None:
        pass

    def _set_led_intensity(self, rgb: tuple[int, int, int]) -> None:
        pass


def fake_rig(with_stage: bool = True, with_camera: bool = False, wall_clock: bool = False) -> Rig:
    """The fakes on a stepped clock (a stand-in for simulation), or with ``wall_clock`` on the
    real-time timebase hardware rigs use (``tick`` sleeps to the next period)."""
    clock: StepClock | RealTimeTimebase = RealTimeTimebase() if wall_clock else StepClock()
    devices = {
        ("hand", ""): FakeHand(clock=clock),
        ("tactile", "index"): PressedTactile("index", clock=clock),
        ("tactile", "thumb"): PressedTactile("thumb", clock=clock),
        ("force_torque", "index"): SlowForceTorque("index", clock=clock),
        ("force_torque", "thumb"): SlowForceTorque("thumb", clock=clock),
    }
    if with_stage:
        devices[("stage", "")] = FakeStage(clock=clock)
    if with_camera:
        devices[("camera", "digit")] = FakeDigit(clock=clock)
    config = RigConfig(name="fake_rig", backend="fake")
    return Rig(config, devices, RigResources(config=config, clock=clock, timebase=clock))


def sine_policy(amplitude: float = 0.2, phase: float = 0.0):  # type: ignore[no-untyped-def]
    def policy(obs: Observation) -> JointTarget:
        q = np.array(HOME)
        q[[0, 1, 2, 3, 12, 13, 14, 15]] += amplitude * np.sin(2 * np.pi * 0.5 * obs.time + phase)
        return JointTarget(q, timestamp=obs.time)

    return policy


def record_fake_episodes(root: Path, n_episodes: int = 3, n_steps: int = 60) -> list[Path]:
    """Episodes alternating twist (-1) and push (+1), each from a fresh rig."""
    paths = []
    for i in range(n_episodes):
        with fake_rig() as rig, Recorder(rig, root, progress=False) as rec:
            task, parameter = ("twist", -1.0) if i % 2 == 0 else ("push", 1.0)
            paths.append(
                rec.run_episode(
                    sine_policy(phase=0.3 * i), n_steps, task=task, task_parameter=parameter,
                    object={"shape": "sphere", "size": 0.04}, stage_offset=[0.001 * i, 0.0, 0.0],
                    controller="sine",
                )
            )
    return paths


KILLED_CHILD = textwrap.dedent(
    """
    import os, sys
    sys.path[:0] = [{here!r}, {root!r}]
    from data_rigs import fake_rig, sine_policy
    from handsdk.data import Recorder
    with fake_rig(with_camera=True) as rig, Recorder(rig, sys.argv[1], progress=False) as rec:
        with rec.episode(task="push") as ep:
            policy = sine_policy()
            for _ in range({steps}):
                obs = rig.observe()
                ep.record(obs, rig.hand.command(policy(obs)))
                rig.tick()
            os._exit(0)                         # dies as a SIGKILL would: no close, no finish
    """
)


def record_killed_episode(root: Path, n_steps: int = 257) -> Path:
    """The ``.partial.h5`` a recording leaves when its process dies after ``n_steps`` steps
    (257 at 100 Hz with the default 1 s bound: two flushes and a half)."""
    here = Path(__file__).parent
    script = root / "killed_child.py"
    script.write_text(KILLED_CHILD.format(here=str(here), root=str(here.parents[1]), steps=n_steps))
    subprocess.run([sys.executable, str(script), str(root)], check=True, timeout=120)
    return sorted(root.glob("episode_*.partial.h5"))[-1]
