"""Live contact perception on a replayed Digit video: (s, x, y, theta) frame by frame.

    python examples/digit_perception.py                      # makes a video of the simulated Digit first
    python examples/digit_perception.py digit.mp4 --mm-per-pixel 0.0487   # a real Digit's recording

The video is served by the ``camera.video`` replay backend as a live camera would serve it; the
reference frame is the one taken at connect (the video's first frame: start the recording with
the gel untouched). Each new frame is turned into the tactile state of seed 003 Sec. 3.2:
strength ``s`` (grasp at 1.8 and above), contact centre ``x, y`` in mm on the gel, angle.
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile

import cv2

from handsdk.backends import RigResources, backend_class
from handsdk.tactile.digit_contact import DigitContactEstimator, GelGeometry


def make_video(path: str) -> None:
    """A stick pressed into the simulated Digit and rolled across it (MuJoCo renders)."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    from handsdk.sim.digit_bench import DigitBench

    bench = DigitBench("stick")
    writer = cv2.VideoWriter(path, cv2.VideoWriter.fourcc(*"MJPG"), 30.0, (240, 320))
    try:
        writer.write(cv2.cvtColor(bench.render(), cv2.COLOR_RGB2BGR))  # untouched: the reference
        for k in range(30):
            phase = 2 * math.pi * k / 30
            bench.press(0.004 * math.sin(phase), 0.0, 0.4 * math.sin(phase / 2), 0.4 + 1.2 * k / 30)
            writer.write(cv2.cvtColor(bench.render(), cv2.COLOR_RGB2BGR))
    finally:
        writer.release()
        bench.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("video", nargs="?", help="a Digit video (default: make one in simulation)")
    parser.add_argument("--mm-per-pixel", type=float, default=None,
                        help="the gel's scale (default: the simulated Digit's for a made video, "
                             "else a real Digit's)")
    args = parser.parse_args()
    path = args.video
    scale = args.mm_per_pixel
    if path is None:
        path = os.path.join(tempfile.mkdtemp(), "digit_stick.avi")
        make_video(path)
        if scale is None:
            from handsdk.sim.digit_render import DigitOptics

            scale = DigitOptics().geometry.mm_per_pixel
    resources = RigResources(config=None)
    camera_class = backend_class("camera", "video")
    camera = camera_class.from_config("thumb", camera_class.Config(path=path), resources)  # type: ignore[attr-defined]
    with camera:
        reference = camera.reference.image
        geometry = GelGeometry(scale) if scale is not None else GelGeometry.real_digit(reference.shape)
        estimator = DigitContactEstimator(reference, geometry)
        last = -1
        print(f"{path}: {camera.stream_mode.name}, {camera.orientation} orientation")
        while True:
            frame = camera.read()
            if frame.frame_number == last:
                break  # the video ended: it stays on its last frame
            last = frame.frame_number
            c = estimator.estimate(frame.image)
            where = (f"x {c.x:+6.2f} mm  y {c.y:+6.2f} mm  angle {math.degrees(c.angle):+6.1f} deg"
                     if c.in_contact else "no contact")
            print(f"frame {frame.frame_number:3d}  t {frame.timestamp:5.2f} s  s {c.strength:5.2f} "
                  f"{'grasp' if c.grasped else 'none '}  {where}")
            resources.timebase.tick(1.0 / camera.stream_mode.fps)  # type: ignore[union-attr]


if __name__ == "__main__":
    main()
