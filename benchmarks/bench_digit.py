"""The Digit: simulated image rate, perception time, driver capture overhead, each in one run.

1. The shaded 320 x 240 tactile image of the bench (a stick pressed into the gel: depth render,
   LED shading, blur, noise) against the device's 60 frames/s, beside a plain MuJoCo depth render
   of the same size (the part of the frame OpenGL makes).
2. Contact perception (s, x, y, theta) per frame against the 2 ms budget.
3. The driver's capture path (its thread, colour order, orientation, numbering) against a bare
   ``cv2.VideoCapture.read`` loop over the same MJPEG file.

Everything runs on one core (OpenCV on one thread, Mesa's llvmpipe rasterising in the calling thread); rates and times are
this process's CPU time (``time.process_time``), so other work on a shared machine does not
count against them (wall-clock rates are printed beside).

    MUJOCO_GL=egl .venv/bin/python benchmarks/bench_digit.py [--frames 300]

Prints numbers and ratios; never fails.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("LP_NUM_THREADS", "0")  # Mesa's software rasteriser in the calling thread

import cv2
import numpy as np

from handsdk.drivers.digit import DigitCamera, DigitConfig
from handsdk.sim.digit_bench import DigitBench
from handsdk.tactile.digit_contact import DigitContactEstimator

DEVICE_FPS = 60.0
BUDGET_MS = 2.0


def rates(frames: int) -> tuple[float, float, list[np.ndarray], np.ndarray, DigitBench]:
    bench = DigitBench("stick")
    reference = bench.render()
    bench.press(0.001, -0.001, 0.5, 1.5)
    depth = bench.renderer.depth
    for _ in range(10):
        bench.render()
    start = time.process_time()
    for _ in range(frames):
        depth.indentation(bench.data)
    depth_fps = frames / (time.process_time() - start)
    images = []
    start, wall = time.process_time(), time.perf_counter()
    for _ in range(frames):
        images.append(bench.render())
    shaded_fps = frames / (time.process_time() - start)
    print(f"(wall clock: shaded {frames / (time.perf_counter() - wall):.1f} frames/s)")
    return depth_fps, shaded_fps, images, reference, bench


def perception_ms(images: list[np.ndarray], reference: np.ndarray, bench: DigitBench) -> float:
    estimator = DigitContactEstimator(reference, bench.optics.geometry)
    for image in images[:10]:
        estimator.estimate(image)
    start = time.process_time()
    for image in images:
        estimator.estimate(image)
    return (time.process_time() - start) / len(images) * 1e3


def capture_overhead(images: list[np.ndarray], frames: int) -> tuple[float, float]:
    """(bare read ms/frame, driver ms/frame) over an MJPEG file of ``images``."""
    path = os.path.join(tempfile.mkdtemp(), "digit.avi")
    writer = cv2.VideoWriter(path, cv2.VideoWriter.fourcc(*"MJPG"), 60.0, (320, 240))
    for image in images:
        writer.write(cv2.cvtColor(cv2.rotate(image, cv2.ROTATE_90_CLOCKWISE), cv2.COLOR_RGB2BGR))
    writer.release()
    cap = cv2.VideoCapture(path)
    start = time.process_time()
    n = 0
    while cap.read()[0]:
        n += 1
    bare = (time.process_time() - start) / n * 1e3
    cap.release()
    config = DigitConfig(source=path, pace_files=False, reference_frames=1, reconnect_interval=0.001)
    with DigitCamera("bench", config) as camera:
        first = camera.stats.frames
        start = time.process_time()  # the whole process: the capture thread and this one
        while camera.stats.frames - first < frames:
            time.sleep(0.001)
        driver = (time.process_time() - start) / (camera.stats.frames - first) * 1e3
    return bare, driver


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--frames", type=int, default=300)
    args = parser.parse_args()
    cv2.setNumThreads(1)
    depth_fps, shaded_fps, images, reference, bench = rates(args.frames)
    print(f"plain MuJoCo depth render 320x240     {depth_fps:7.1f} frames/s")
    print(f"shaded Digit image 320x240            {shaded_fps:7.1f} frames/s  = {shaded_fps / DEVICE_FPS:.2f} x "
          f"the device's {DEVICE_FPS:.0f} fps ({shaded_fps / depth_fps:.2f} x the plain depth render)")
    ms = perception_ms(images, reference, bench)
    print(f"perception (s, x, y, theta)           {ms:7.3f} ms/frame = {ms / BUDGET_MS:.2f} x the "
          f"{BUDGET_MS:.0f} ms budget")
    bare, driver = capture_overhead(images[: min(len(images), 120)], args.frames)
    print(f"bare VideoCapture.read (MJPEG file)   {bare:7.3f} ms/frame")
    print(f"driver capture path, same file        {driver:7.3f} ms/frame = {driver / bare:.2f} x bare "
          f"(+{driver - bare:.3f} ms: thread, RGB, orientation, numbering)")
    bench.close()


if __name__ == "__main__":
    main()
