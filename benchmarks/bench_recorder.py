"""Recording the full sim rig at 100 Hz: what the recorder costs, against the control period.

The seeds' rig on MuJoCo (Allegro hand, 2 x 24 tri-axial taxels, 2 F/T sensors, stage) runs a
hold controller; the same loop is timed without and with the recorder in one run, in alternating
blocks of 100 steps. The recorder's cost includes reading the stage, which ``rig.observe()`` does
not.

    .venv/bin/python benchmarks/bench_recorder.py [--steps 3000]

Prints the recorder's cost per step (mean and worst, flushes included) as a ratio to the 10 ms
control period (goal: under 0.05), and the recording loop's speed as a ratio to real time.

Then compression: the rig, and the rig plus a tactile camera at 30 fps (QVGA), each recorded with
and without compression (deflate of taxel and image streams) in one run; prints MB per recorded
minute, the size ratio, and the recorder's mean and worst step cost with each (with the camera,
the cost includes making its frames, which the recorder reads). The seeds' rig has no camera,
so the images are synthetic gel frames (smooth LED shading, a moving contact, sensor noise of
2 grey levels) that compress as a real sensor's do, not as a flat test image would.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from handsdk.config import seed_rig_config
from handsdk.data import EpisodeRecording, Recorder
from handsdk.interfaces import CameraImage, CameraSpec, JointTarget, StreamMode, TactileCamera
from handsdk.interfaces.camera import DIGIT_STREAMS
from handsdk.interfaces.hand import hold_target
from handsdk.rig import Rig


class GelFrames(TactileCamera):
    """Synthetic 320 x 240 gel images at 30 fps of the rig's time: smooth shading, a contact
    blob moving across, Gaussian noise (sigma 2 grey levels)."""

    backend = "bench"

    def __init__(self, name: str = "digit", **kwargs: object) -> None:
        super().__init__(name, CameraSpec(DIGIT_STREAMS, default_mode="QVGA_30"), **kwargs)  # type: ignore[arg-type]
        h, w = 240, 320
        y, x = np.mgrid[0:h, 0:w]
        self._x, self._y = x, y
        self._shade = np.stack([90 + 60 * x / w, 110 + 50 * y / h, 140 - 40 * x / w], axis=-1)
        self._rng = np.random.default_rng(0)
        self._last: CameraImage | None = None

    def _read(self) -> CameraImage:
        t = np.floor(self.clock.now() * 30 + 1e-9) / 30
        if self._last is not None and self._last.timestamp == t:
            return self._last  # the newest frame, as a camera between frames returns it
        cx, cy = 160 + 80 * np.sin(t), 120 + 40 * np.cos(t)
        blob = 50 * np.exp(-((self._x - cx) ** 2 + (self._y - cy) ** 2) / (2 * 25.0**2))
        image = self._shade + blob[..., None] * np.array([1.0, -0.5, 0.3]) + self._rng.normal(0, 2, self._shade.shape)
        self._last = CameraImage(t, self.name, np.clip(image, 0, 255).astype(np.uint8), self.stream_mode.name)
        return self._last

    def _set_stream_mode(self, mode: StreamMode) -> None:
        pass

    def _set_led_intensity(self, rgb: tuple[int, int, int]) -> None:
        pass


def with_camera(rig: Rig) -> Rig:
    """The rig's devices plus a :class:`GelFrames` camera on the rig's clock."""
    devices = {(d.role, "" if d.role in ("hand", "stage") else d.name): d for d in rig.devices()}
    camera = GelFrames(clock=rig.timebase)
    camera.connect()
    camera.activate()
    devices[("camera", "digit")] = camera
    return Rig(rig.config, devices, rig.resources)


def recorded_step(rig: Rig, ep: EpisodeRecording, target: JointTarget) -> float:
    """Observe, command, record and tick once; returns what recording cost (s)."""
    obs = rig.observe()
    sent = rig.hand.command(target)
    t = time.perf_counter()
    ep.record(obs, sent)
    cost = time.perf_counter() - t
    rig.tick()
    return cost


def size_and_cost(rig: Rig, out: Path, compression: bool, n: int) -> tuple[float, float, float]:
    """Record ``n`` steps; returns (bytes written, mean and worst recorder cost per step, s)."""
    target = hold_target(rig.observe().hand)
    costs = np.empty(n)
    with Recorder(rig, out, progress=False, compression=compression) as recorder:
        with recorder.episode(task="bench") as ep:
            for k in range(n):
                costs[k] = recorded_step(rig, ep, target)
    size = sum(p.stat().st_size for p in recorder.finished)
    return float(size), float(costs.mean()), float(costs.max())


def compression_report(n: int) -> None:
    per_minute = 60.0 / (n * 0.01)
    with Rig.from_config(seed_rig_config()) as sim, tempfile.TemporaryDirectory() as out:
        for label, rig in (("sim rig", sim), ("sim rig + 30 fps QVGA camera", with_camera(sim))):
            runs: dict[bool, list[tuple[float, float, float]]] = {False: [], True: []}
            for rep in range(2):  # alternating, so load from other processes hits both alike
                for on in (False, True):
                    runs[on].append(size_and_cost(rig, Path(out) / f"{label}{on}{rep}", on, n))
            (raw, raw_mean, raw_worst), (packed, mean, worst) = (
                (float(np.mean([r[0] for r in runs[on]])), float(np.mean([r[1] for r in runs[on]])),
                 max(r[2] for r in runs[on])) for on in (False, True))
            print(f"{label}: MB per recorded minute, compressed vs not: {packed * per_minute / 1e6:.1f} vs "
                  f"{raw * per_minute / 1e6:.1f}, ratio {packed / raw:.3f} (N={n})")
            print(f"{label}: recorder cost per step, compressed vs not: mean {mean * 1e6:.0f} vs "
                  f"{raw_mean * 1e6:.0f} us, ratio {mean / raw_mean:.2f}; worst {worst * 1e6:.0f} vs "
                  f"{raw_worst * 1e6:.0f} us, ratio {worst / raw_worst:.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000, help="control steps (100 Hz) per run")
    parser.add_argument("--compression-steps", type=int, default=1500, help="steps per compression run")
    args = parser.parse_args()
    n = args.steps
    block = 100  # bare and recorded blocks alternate, so load from other processes hits both alike
    costs = np.empty(n)
    bare = recorded = 0.0
    with Rig.from_config(seed_rig_config()) as rig, tempfile.TemporaryDirectory() as out:
        target = hold_target(rig.observe().hand)
        with Recorder(rig, out, progress=False) as recorder, recorder.episode(task="bench") as ep:
            for start in range(0, n, block):
                t0 = time.perf_counter()
                for _ in range(block):
                    rig.observe()
                    rig.hand.command(target)
                    rig.tick()
                t1 = time.perf_counter()
                for k in range(start, start + block):
                    costs[k] = recorded_step(rig, ep, target)
                bare += t1 - t0
                recorded += time.perf_counter() - t1
        period = rig.period
    simulated = n * period
    print(f"recorder cost per step vs control period: mean {costs.mean() * 1e6:.0f} us vs "
          f"{period * 1e6:.0f} us, ratio {costs.mean() / period:.4f} (N={n})")
    print(f"recorder worst step (a flush) vs control period: {costs.max() * 1e6:.0f} us vs "
          f"{period * 1e6:.0f} us, ratio {costs.max() / period:.4f}; p99 {np.percentile(costs, 99) * 1e6:.0f} us")
    print(f"sim rig loop, recording vs not: {recorded:.3f} s vs {bare:.3f} s, ratio {recorded / bare:.3f} (N={n})")
    print(f"recording the sim rig vs real time: {simulated:.1f} s recorded in {recorded:.2f} s, "
          f"ratio {simulated / recorded:.1f}x real time")
    compression_report(args.compression_steps)


if __name__ == "__main__":
    main()
