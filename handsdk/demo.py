"""The main job: the interpolation twist in simulation from a centred and off-centre grasps.

Prints a table of outcomes (one per stage offset), and writes a filmstrip of the motion (camera
frames with the taxel maps of both fingertips at a few instants) for the centred grasp and for
the first off-centre grasp that fails, plus the outcomes as markdown and JSON.
"""

from __future__ import annotations

import json
import logging
import time
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from handsdk.config import seed_rig_config
from handsdk.evaluation.episode import run_episode, world_of
from handsdk.evaluation.outcome import Outcome
from handsdk.interfaces import JointTarget, Observation
from handsdk.rig import Rig
from handsdk.skills.interpolation import InterpolationSkill
from handsdk.skills.postures import load_postures

if TYPE_CHECKING:
    from handsdk.sim.render import Filmstrip

logger = logging.getLogger(__name__)

# Stage offsets, m (x along the index fingertip, y across it), on the seeds' 2.5 mm grid.
DEMO_OFFSETS = [(0.0, 0.0), (2.5e-3, 0.0), (-2.5e-3, 0.0), (0.0, 2.5e-3), (0.0, -2.5e-3),
                (5e-3, 0.0), (-5e-3, 0.0), (0.0, 5e-3), (0.0, -5e-3)]
SNAPSHOTS = (0.0, 1.0, 2.0, 3.0, 4.0)  # s into the motion


def outcome_row(o: Outcome) -> str:
    def contact(c: tuple[float, float] | None) -> str:
        return "-" if c is None else f"{c[0] * 1e3:+.1f} mm, {np.degrees(c[1]):+.0f} deg"

    return (f"| {o.offset[0] * 1e3:+5.1f} | {o.offset[1] * 1e3:+5.1f} | "
            f"{'yes' if o.success else 'no':>7} | {o.reason:<24} | {contact(o.final_contacts[0]):>18} | "
            f"{contact(o.final_contacts[1]):>18} |")


TABLE_HEAD = ("| x mm  | y mm  | success | outcome                  |  index contact     |"
              "  thumb contact     |\n|------:|------:|--------:|:-------------------------|"
              "-------------------:|-------------------:|")


class _Snapshots:
    """Captures the filmstrip at the ``SNAPSHOTS`` instants of a motion (or nothing)."""

    def __init__(self, film: "Filmstrip | None") -> None:
        self.film = film
        self.t0 = 0.0
        self.pending = list(SNAPSHOTS)
        if film is not None:
            film.columns.clear()

    def start(self, obs: Observation) -> None:
        self.t0 = obs.time
        self.step(obs, None)

    def step(self, obs: Observation, sent: JointTarget | None) -> None:
        if self.film is not None and self.pending and obs.time - self.t0 >= self.pending[0] - 1e-6:
            self.film.capture(f"t = {self.pending.pop(0):.0f} s")


def run_demo(out: Path, task: str = "twist", postures_name: str = "sphere_40",
             offsets: list[tuple[float, float]] = DEMO_OFFSETS, seed: int = 0) -> list[Outcome]:
    from handsdk.sim.render import Filmstrip, write_png

    out.mkdir(parents=True, exist_ok=True)
    postures = load_postures(postures_name)
    outcomes: list[Outcome] = []
    strips: list[np.ndarray] = []
    start = time.perf_counter()
    print(f"handsdk demo: interpolation {task} of a 40 mm sphere in MuJoCo, {len(offsets)} stage offsets")
    print(TABLE_HEAD)
    with Rig.from_config(seed_rig_config(seed=seed)) as rig:
        world = world_of(rig)
        try:
            film = Filmstrip(world)
        except Exception as err:  # noqa: BLE001 -- no GL context: still run and print the table
            logger.warning("offscreen rendering unavailable (%s); no filmstrip. Set MUJOCO_GL=egl "
                           "(GPU/EGL) or MUJOCO_GL=osmesa (CPU, needs libosmesa6).", err)
            film = None
        try:
            for k, (x, y) in enumerate(offsets):
                # Film the centred run and the first off-centre run that fails.
                want_film = film is not None and len(strips) < 2
                snapshots = _Snapshots(film if want_film else None)
                outcome = run_episode(rig, InterpolationSkill(postures, period=rig.period), postures,
                                      task, (x, y, 0.0), on_start=snapshots.start,
                                      on_step=snapshots.step)
                outcomes.append(outcome)
                print(outcome_row(outcome), flush=True)
                if film is not None and want_film and (k == 0 or not outcome.success):
                    label = "centred" if k == 0 else f"offset x {x * 1e3:+.1f} mm, y {y * 1e3:+.1f} mm"
                    strips.append(film.image(f"{task}, interpolation control, {label}: {outcome.reason}"))
        finally:
            if film is not None:
                film.close()
    picture = out / f"{task}_filmstrip.png"
    if strips:
        write_png(str(picture), strips)
    n_ok = sum(o.success for o in outcomes)
    (out / "outcomes.md").write_text(TABLE_HEAD + "\n" + "\n".join(outcome_row(o) for o in outcomes) + "\n")
    (out / "outcomes.json").write_text(json.dumps([asdict(o) for o in outcomes], indent=1))
    print(f"{n_ok}/{len(outcomes)} succeeded; picture: {picture}; tables: {out / 'outcomes.md'} "
          f"({time.perf_counter() - start:.1f} s)")
    return outcomes
