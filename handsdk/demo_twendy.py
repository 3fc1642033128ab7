"""``handsdk demo --hand twendy-one``: seed 000's regrasp by interpolation control on the simulated
TWENDY-ONE, with the skin drawn.

The stage places spheres, cylinders, eggs and cubes of 20-60 mm at the start pinch's centre and
5 mm off it; interpolation control moves the object from the bottom of the index fingertip to its
side (seed 000 Fig. 3). Prints one row per object and writes a filmstrip of the centred 40 mm
sphere: the scene with every skin sensor coloured by its reading, and the 241 sensors' map.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from pathlib import Path

import mujoco
import numpy as np

from handsdk.hands import twendy_one as t1
from handsdk.rig import Rig
from handsdk.sim.config import ObjectConfig
from handsdk.sim.tasks.twendy_regrasp import (
    RegraspOutcome,
    interpolation,
    regrasp_postures,
    regrasp_rig,
    run_regrasp_trial,
)
from handsdk.sim.twendy_world import TwendyWorld

logger = logging.getLogger(__name__)

OBJECTS = (("sphere", 0.02), ("sphere", 0.04), ("sphere", 0.06), ("cylinder", 0.04), ("egg", 0.04),
           ("cube", 0.04))
OFFSETS = ((0.0, 0.0, 0.0), (0.005, 0.0, 0.0), (-0.005, 0.0, 0.0), (0.0, 0.005, 0.0), (0.0, -0.005, 0.0))
SKIN_FULL_SCALE = 2.0  # N at which a sensor is drawn fully lit
SKIN_GROUP = 4  # the skin sites' geom group (drawn in the demo only)


class SkinFilm:
    """Frames of the scene with the skin sites coloured by their normal force, over the skin map."""

    def __init__(self, world: TwendyWorld, width: int = 320, height: int = 240) -> None:
        self.world = world
        self.width = width
        try:
            self.renderer: mujoco.Renderer | None = mujoco.Renderer(world.model, height, width)
        except mujoco.FatalError as err:  # no OpenGL here: the skin map alone is still drawn
            logger.warning("offscreen rendering unavailable (%s); the filmstrip shows the skin map only. "
                           "Set MUJOCO_GL=egl (GPU/EGL) or MUJOCO_GL=osmesa before starting.", err)
            self.renderer = None
        self.option = mujoco.MjvOption()
        self.option.sitegroup[SKIN_GROUP] = 1
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.distance, self.camera.azimuth, self.camera.elevation = 0.32, 150.0, -20.0
        m = world.model
        self._sites = np.array([m.site(f"skin{n:03d}").id for n in range(t1.N_SKIN_SENSORS)])
        self.columns: list[np.ndarray] = []

    def capture(self, label: str) -> None:
        import cv2

        from handsdk.sim.render import taxel_map

        w = self.world
        force = w.skin_forces()
        level = np.clip(force / SKIN_FULL_SCALE, 0.0, 1.0)
        w.model.site_rgba[self._sites] = np.stack([0.2 + 0.8 * level, 0.5 * (1 - level), 1.0 - level,
                                                   0.25 + 0.75 * level], axis=1)
        forces = np.zeros((t1.N_SKIN_SENSORS, 3))
        forces[:, 2] = force
        skin = taxel_map(w.layout, forces, full_scale=SKIN_FULL_SCALE, title=f"skin (241), {label}")
        skin = cv2.resize(skin, (self.width, int(skin.shape[0] * self.width / skin.shape[1])),
                          interpolation=cv2.INTER_NEAREST)
        if self.renderer is None:
            self.columns.append(skin)
            return
        self.camera.lookat[:] = w.pad_centre("index") * 0.5 + w.pad_centre("thumb") * 0.5
        self.renderer.update_scene(w.data, camera=self.camera, scene_option=self.option)
        frame = self.renderer.render().copy()
        cv2.putText(frame, label, (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA)
        self.columns.append(np.concatenate([frame, skin], axis=0))

    def close(self) -> None:
        if self.renderer is not None:
            self.renderer.close()


def cell(o: RegraspOutcome) -> str:
    return f"{'ok ' if o.success else 'FAIL'} {o.turn_end_deg:3.0f}deg" + ("" if o.held else " dropped")


def run_twendy_demo(out: Path, seed: int = 0, film: bool = True,
                    objects: Sequence[tuple[str, float]] = OBJECTS,
                    offsets: Sequence[tuple[float, float, float]] = OFFSETS,
                    watch: Callable[[Rig], None] | None = None) -> list[list[RegraspOutcome]]:
    """Every object at every offset by interpolation; a table on stdout and a filmstrip in ``out``.
    ``watch`` sees each object's rig first (a live view, :mod:`handsdk.viz`)."""
    out.mkdir(parents=True, exist_ok=True)
    labels = [f"x{o[0] * 1e3:+.0f} y{o[1] * 1e3:+.0f} mm" for o in offsets]
    print("handsdk demo: seed 000's regrasp (index fingertip bottom -> side) on the simulated TWENDY-ONE "
          "by interpolation control; turn = fingertip line from vertical at the end")
    print(f"{'object':14s}" + "".join(f"{label:>20s}" for label in labels))
    rows = []
    for shape, size in objects:
        postures = regrasp_postures(shape, size)
        with regrasp_rig(ObjectConfig(shape=shape, size=size, mass=0.02), seed=seed) as rig:
            if watch is not None:
                watch(rig)
            row = [run_regrasp_trial(rig, postures, offset, interpolation) for offset in offsets]
        rows.append(row)
        print(f"{shape + f' {size * 1e3:.0f}mm':14s}" + "".join(f"{cell(o):>20s}" for o in row))
    total = sum(o.success for row in rows for o in row)
    print(f"{total} of {sum(len(r) for r in rows)} trials turned the object to the index fingertip's side")
    if film:
        _filmstrip(out / "twendy_regrasp.png", seed)
    return rows


def _filmstrip(path: Path, seed: int) -> None:
    from handsdk.sim.render import write_png

    postures = regrasp_postures("sphere", 0.04)
    with regrasp_rig(ObjectConfig(shape="sphere", size=0.04, mass=0.02), seed=seed) as rig:
        world: TwendyWorld = rig.hand.world  # type: ignore[attr-defined]
        film = SkinFilm(world)

        def capture(r: Rig, k: int) -> None:
            if k % 70 == 0:
                film.capture(f"t = {k * 0.01:.1f} s")

        try:
            run_regrasp_trial(rig, postures, (0.0, 0.0, 0.0), interpolation, on_step=capture)
            film.capture("end")
            write_png(str(path), [np.concatenate(film.columns, axis=1)])
        finally:
            film.close()
    print(f"filmstrip: {path}")
