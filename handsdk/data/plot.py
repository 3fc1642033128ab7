"""A PNG overview of one episode: joints, fingertip forces and taxel maps (OpenCV only).

Drawn with OpenCV, already a dependency, so no plotting library is needed. Top: the active
joints (rad) against time; middle: F/T forces (N) against time; bottom: the normal force (N) of
each tactile array on its layout grid at the step of largest total taxel force.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import numpy.typing as npt

from handsdk.data.episode import Episode
from handsdk.data.errors import StorageError

WIDTH, PANEL_H, MARGIN = 1000, 260, 50
COLOURS = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
           (140, 86, 75), (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207)]


def _bgr(rgb: tuple[int, int, int]) -> tuple[int, int, int]:
    return rgb[2], rgb[1], rgb[0]


def _line_panel(
    img: npt.NDArray[np.uint8], top: int, title: str, t: npt.NDArray[np.float64],
    series: list[tuple[str, npt.NDArray[np.float64]]],
) -> None:
    x0, x1, y0, y1 = MARGIN, WIDTH - 160, top + 25, top + PANEL_H - 25
    cv2.rectangle(img, (x0, y0), (x1, y1), (0, 0, 0), 1)
    cv2.putText(img, title, (x0, top + 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
    if t.size < 2 or not series:
        return
    values = np.concatenate([v for _, v in series])
    lo, hi = float(np.nanmin(values)), float(np.nanmax(values))
    hi = hi if hi > lo else lo + 1.0
    for label, y in ((f"{hi:.3g}", y0 + 10), (f"{lo:.3g}", y1)):
        cv2.putText(img, label, (2, y), cv2.FONT_HERSHEY_SIMPLEX, 0.35, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(img, f"{t[-1] - t[0]:.2f} s", (x1 - 50, y1 + 15), cv2.FONT_HERSHEY_SIMPLEX, 0.35,
                (0, 0, 0), 1, cv2.LINE_AA)
    xs = x0 + (t - t[0]) / max(t[-1] - t[0], 1e-9) * (x1 - x0)
    for i, (label, v) in enumerate(series):
        ys = y1 - (v - lo) / (hi - lo) * (y1 - y0)
        pts = np.stack([xs, ys], axis=1).astype(np.int32).reshape(-1, 1, 2)
        colour = _bgr(COLOURS[i % len(COLOURS)])
        cv2.polylines(img, [pts], False, colour, 1, cv2.LINE_AA)
        cv2.putText(img, label, (x1 + 10, y0 + 12 + 14 * i), cv2.FONT_HERSHEY_SIMPLEX, 0.4, colour, 1, cv2.LINE_AA)


def _taxel_panel(img: npt.NDArray[np.uint8], top: int, episode: Episode) -> None:
    arrays = [p for p in episode.streams if p.startswith("tactile/")]
    cv2.putText(img, "taxel normal force (N) at the step of largest total force", (MARGIN, top + 18),
                cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
    if not arrays or not len(episode.steps):
        return
    forces = {p: episode.at_steps(p, "forces") for p in arrays}
    k = int(np.argmax(sum(np.abs(f[..., 2]).sum(axis=1) for f in forces.values())))
    vmax = max(float(np.max(f[k, :, 2])) for f in forces.values()) or 1.0
    cell = 32
    for i, p in enumerate(arrays):
        layout = episode.stream(p).layout
        grid = layout.to_grid(forces[p][k][:, 2:3])[0]
        scaled = np.clip(grid / vmax * 255, 0, 255).astype(np.uint8)
        colour = cv2.applyColorMap(scaled, cv2.COLORMAP_VIRIDIS)
        colour[~layout.mask] = 255
        big = cv2.resize(colour, (grid.shape[1] * cell, grid.shape[0] * cell), interpolation=cv2.INTER_NEAREST)
        x, y = MARGIN + i * (big.shape[1] + 80), top + 35
        img[y:y + big.shape[0], x:x + big.shape[1]] = big
        cv2.putText(img, p.split("/")[1], (x, y + big.shape[0] + 15), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                    (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(img, f"t = {episode.steps.time[k]:.2f} s, max {vmax:.3g} N", (WIDTH - 330, top + 60),
                cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1, cv2.LINE_AA)


def plot_episode(episode: Episode, path: str | Path) -> Path:
    """Write the overview PNG of ``episode`` to ``path``; returns the path."""
    img = np.full((3 * PANEL_H, WIDTH, 3), 255, np.uint8)
    t = episode.steps.time
    names = list(episode.attrs.get("hand", {}).get("joint_names", []))
    active = list(episode.attrs.get("hand", {}).get("active_joints", [])) or list(range(len(names)))
    q = episode.at_steps("hand", "positions") if len(episode.steps) else np.zeros((0, 0))
    joints = [(names[j] if j < len(names) else str(j), q[:, j]) for j in active if q.size]
    _line_panel(img, 0, f"{episode.path.name}: joints (rad)", t, joints)
    forces = []
    for p in (p for p in episode.streams if p.startswith("force_torque/")):
        f = episode.at_steps(p, "force")
        forces += [(f"{p.split('/')[1]} f{axis}", f[:, i]) for i, axis in enumerate("xyz")]
    _line_panel(img, PANEL_H, "F/T force (N)", t, forces)
    _taxel_panel(img, 2 * PANEL_H, episode)
    path = Path(path)
    if not cv2.imwrite(str(path), img):
        raise StorageError(f"could not write the plot {path} (does its folder exist? is it a .png?)")
    return path
