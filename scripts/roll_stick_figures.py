"""Draw the roll-stick figures into docs/roll_stick/: the filtered action set and the heat map.

    MUJOCO_GL=egl .venv/bin/python scripts/roll_stick_figures.py

* ``actions.png``: left, where each filtered posture puts the index tip's sphere over the
  thumb's gel (x, y in the gel frame, colour: its depth, i.e. how hard it presses); right, the
  scene rendered at four of the postures with the stick between the tips;
* ``heat_map.png``: M(x, y) = max_a Pr(x, y | a) over the safe actions from one held start
  state of the shipped model (seed 003 Fig. 2), with the start contact (white) and the
  brightest point (the ratio-1.0 action, black).
"""

from __future__ import annotations

from pathlib import Path

import cv2
import mujoco
import numpy as np

from handsdk.roll_stick.actions import BOX_X, BOX_Y, filter_actions
from handsdk.roll_stick.choice import ActionChooser, heat_map
from handsdk.roll_stick.data import put_back
from handsdk.roll_stick.scene import RollScene
from handsdk.roll_stick.weights import load_dynamics, shipped_dynamics_path

OUT = Path("docs/roll_stick")
PX_PER_MM = 20


def _scatter(tips: np.ndarray) -> np.ndarray:
    w, h = int(2 * BOX_X * 1e3 * PX_PER_MM) + 80, int(2 * BOX_Y * 1e3 * PX_PER_MM) + 80
    canvas = np.full((h, w, 3), 255, np.uint8)
    z = tips[:, 2]
    shade = ((z - z.min()) / max(1e-9, np.ptp(z)) * 255).astype(np.uint8)
    colours = cv2.applyColorMap(shade[:, None], cv2.COLORMAP_VIRIDIS)[:, 0]
    for (x, y, _), colour in zip(tips, colours):
        centre = (int(w / 2 + x * 1e3 * PX_PER_MM), int(h / 2 + y * 1e3 * PX_PER_MM))
        cv2.circle(canvas, centre, 4, tuple(int(c) for c in colour), -1)
    cv2.rectangle(canvas, (40, 40), (w - 40, h - 40), (0, 0, 0), 1)
    cv2.putText(canvas, f"{len(tips)} postures", (5, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1)
    return canvas


def _renders(scene: RollScene, actions: np.ndarray, n: int = 4) -> np.ndarray:
    renderer = mujoco.Renderer(scene.model, 240, 320)
    camera = mujoco.MjvCamera()
    tiles = []
    for k in np.linspace(0, len(actions) - 1, n).astype(int):
        scene.place(actions[k])
        origin, _ = scene.gel_frame()
        camera.lookat[:] = origin
        camera.distance, camera.azimuth, camera.elevation = 0.18, 150.0, -20.0
        renderer.update_scene(scene.data, camera)
        tiles.append(cv2.cvtColor(renderer.render(), cv2.COLOR_RGB2BGR))
    renderer.close()
    return np.vstack([np.hstack(tiles[:2]), np.hstack(tiles[2:4])])


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    scene = RollScene("stick")
    action_set = filter_actions(scene)
    left = _scatter(action_set.tip_in_gel)
    right = _renders(scene, action_set.actions)
    pad = np.full((right.shape[0], left.shape[1], 3), 255, np.uint8)
    pad[: min(left.shape[0], right.shape[0])] = left[: right.shape[0]]
    cv2.imwrite(str(OUT / "actions.png"), np.hstack([pad, right]))

    model, card = load_dynamics(shipped_dynamics_path("dynamics"))
    chooser = ActionChooser(model, card.action_array(), card.grasp_strength)
    start = put_back(scene, card.action_array(), np.random.default_rng(7))
    evaluation = chooser.evaluate(start.tactile(), start.hand.angles)
    grid, xs, ys = heat_map(evaluation)
    image = cv2.applyColorMap((grid * 255).astype(np.uint8), cv2.COLORMAP_INFERNO)
    scale = 3
    image = cv2.resize(image, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)

    def pixel(x: float, y: float) -> tuple[int, int]:
        return int((x - xs[0]) / (xs[1] - xs[0]) * scale), int((y - ys[0]) / (ys[1] - ys[0]) * scale)

    cv2.circle(image, pixel(start.contact.x, start.contact.y), 6, (255, 255, 255), 2)
    best = chooser.at_ratio(evaluation, 1.0)
    mean = evaluation.prediction.mean[best].numpy()
    cv2.drawMarker(image, pixel(float(mean[1]), float(mean[2])), (0, 0, 0), cv2.MARKER_CROSS, 14, 2)
    cv2.putText(image, f"{int(evaluation.safe.sum())}/{len(evaluation.safe)} safe", (5, 20),
                cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255, 255, 255), 1)
    cv2.imwrite(str(OUT / "heat_map.png"), image)
    print(f"wrote {OUT}/actions.png ({len(action_set)} postures) and {OUT}/heat_map.png")


if __name__ == "__main__":
    main()
