"""The pictures of docs/hardware/digit.md: a sphere, a stick at several angles and an edge pressed
into the simulated Digit (sensor noise off, which PNG would not compress), each with what
perception reads from it: the centre, the axis of an elongated contact, the strength s.

    MUJOCO_GL=egl .venv/bin/python scripts/digit_pictures.py docs/hardware/digit
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import cv2
import numpy as np

from handsdk.sim.digit_bench import DigitBench
from handsdk.sim.digit_render import DigitOptics
from handsdk.tactile.digit_contact import DigitContact, DigitContactEstimator


def annotate(image: np.ndarray, contact: DigitContact, mm_per_pixel: float) -> np.ndarray:
    out = np.ascontiguousarray(image[:, :, ::-1])
    rows, cols = out.shape[:2]
    if contact.in_contact and contact.major > 1.5 * contact.minor:  # an axis only where there is one
        cx = (cols - 1) / 2 + contact.x / mm_per_pixel
        cy = (rows - 1) / 2 + contact.y / mm_per_pixel
        dx, dy = 60 * math.cos(contact.angle), 60 * math.sin(contact.angle)
        cv2.line(out, (round(cx - dx), round(cy - dy)), (round(cx + dx), round(cy + dy)), (255, 255, 255), 1,
                 cv2.LINE_AA)
        cv2.circle(out, (round(cx), round(cy)), 3, (255, 255, 255), -1, cv2.LINE_AA)
    label = f"s {contact.strength:.1f}" + (f"  {math.degrees(contact.angle):+.0f} deg" if contact.in_contact else "")
    cv2.putText(out, label, (6, rows - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1, cv2.LINE_AA)
    return out


def panel(shape: str, poses: list[tuple[float, float, float, float]]) -> np.ndarray:
    bench = DigitBench(shape, DigitOptics(noise_std=0.0))  # type: ignore[arg-type]  # noise-free: small files
    try:
        estimator = DigitContactEstimator(bench.render(), bench.optics.geometry)
        tiles = []
        for x, y, angle, force in poses:
            bench.press(x, y, angle, force)
            image = bench.render()
            tiles.append(annotate(image, estimator.estimate(image), bench.optics.geometry.mm_per_pixel))
        return np.hstack(tiles)
    finally:
        bench.close()


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    pictures = {
        "sphere": panel("sphere", [(0.0, 0.0, 0.0, 0.5), (0.002, -0.004, 0.0, 2.0)]),
        "stick": panel("stick", [(0.0, 0.0, a, 1.5) for a in (0.0, math.pi / 6, math.pi / 3, math.pi / 2)]),
        "edge": panel("edge", [(0.0, 0.002, 0.3, 1.0), (-0.003, 0.0, -0.8, 3.0)]),
    }
    for name, image in pictures.items():
        cv2.imwrite(str(out / f"{name}.png"), image, [cv2.IMWRITE_PNG_COMPRESSION, 9])


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "docs/hardware/digit"))
