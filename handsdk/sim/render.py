"""Offscreen pictures of the world: camera frames and taxel maps, composed into a filmstrip.

Rendering needs an OpenGL context; headless machines use EGL (``MUJOCO_GL=egl``, which the
``handsdk`` command sets if nothing else is set) or OSMesa.
"""

from __future__ import annotations

import cv2
import mujoco
import numpy as np

from handsdk.interfaces.layout import TactileLayout
from handsdk.sim.world import World

CELL = 22  # px per taxel cell in the maps


def taxel_map(layout: TactileLayout, forces: np.ndarray, full_scale: float = 0.15,
              title: str = "") -> np.ndarray:
    """An RGB picture of one array: colour = normal force (0..``full_scale`` N), arrows = shear.

    Rows are drawn top to bottom from the fingertip's end (row 0), as in seed 001 Fig. 3.
    """
    rows, cols = layout.grid_shape
    img = np.full((rows * CELL + 16, cols * CELL, 3), 255, np.uint8)
    normal = np.clip(forces[:, 2] / full_scale, 0, 1)
    colours = cv2.applyColorMap((normal * 255).astype(np.uint8).reshape(-1, 1), cv2.COLORMAP_INFERNO)
    for k, (r, c) in enumerate(layout.cells):
        y0, x0 = 16 + r * CELL, c * CELL
        bgr = colours[k, 0]
        img[y0 + 1:y0 + CELL - 1, x0 + 1:x0 + CELL - 1] = bgr[::-1]
        shear = forces[k, :2] / full_scale * CELL
        centre = (x0 + CELL // 2, y0 + CELL // 2)
        tip = (int(centre[0] + shear[1]), int(centre[1] - shear[0]))
        cv2.arrowedLine(img, centre, tip, (80, 200, 255), 1, tipLength=0.3)
    mask = ~layout.mask
    for r, c in zip(*np.nonzero(mask)):
        img[16 + r * CELL + 1:16 + (r + 1) * CELL - 1, c * CELL + 1:(c + 1) * CELL - 1] = 200
    cv2.putText(img, title, (2, 12), cv2.FONT_HERSHEY_SIMPLEX, 0.38, (0, 0, 0), 1, cv2.LINE_AA)
    return img


class Filmstrip:
    """Collects frames of a run (camera image over the taxel map of every tactile fingertip) and
    writes one PNG."""

    def __init__(self, world: World, width: int = 320, height: int = 240) -> None:
        self.world = world
        self.renderer = mujoco.Renderer(world.model, height, width)
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.distance = 0.21
        self.camera.azimuth = 120.0
        self.camera.elevation = -15.0
        self.columns: list[np.ndarray] = []

    def capture(self, label: str) -> None:
        w = self.world
        self.camera.lookat[:] = w.stage_origin
        self.renderer.update_scene(w.data, camera=self.camera)
        frame = self.renderer.render().copy()
        cv2.putText(frame, label, (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA)
        maps = [taxel_map(w.tactile_layout(f), w.taxel_forces(f), title=f) for f in w.tactile_fingers]
        strip = np.concatenate(maps, axis=1)
        pad = np.full((strip.shape[0], frame.shape[1], 3), 255, np.uint8)
        x0 = (frame.shape[1] - strip.shape[1]) // 2
        pad[:, x0:x0 + strip.shape[1]] = strip
        self.columns.append(np.concatenate([frame, pad], axis=0))

    def image(self, title: str = "") -> np.ndarray:
        body = np.concatenate(self.columns, axis=1)
        head = np.full((24, body.shape[1], 3), 255, np.uint8)
        cv2.putText(head, title, (6, 17), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 0, 0), 1, cv2.LINE_AA)
        return np.concatenate([head, body], axis=0)

    def close(self) -> None:
        self.renderer.close()


def write_png(path: str, rows: list[np.ndarray]) -> None:
    """Stack RGB images vertically (padded to one width) and write a PNG."""
    width = max(r.shape[1] for r in rows)
    padded = [np.pad(r, ((0, 0), (0, width - r.shape[1]), (0, 0)), constant_values=255) for r in rows]
    cv2.imwrite(str(path), cv2.cvtColor(np.concatenate(padded, axis=0), cv2.COLOR_RGB2BGR))
