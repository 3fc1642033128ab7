"""The main job: the twist in simulation from centred and off-centre grasps, by interpolation
control, by the learned CNN-LSTM shipped in the package and by the shipped correction map
(:mod:`handsdk.skills.correction_map`), side by side.

Prints a table of outcomes (one row per stage offset, one column per controller) and writes a
filmstrip of the motion (camera frames with the taxel maps of both fingertips at a few instants)
for the centred grasp and, for each controller, for the first off-centre grasp where
interpolation fails; plus the outcomes as markdown and JSON.
"""

from __future__ import annotations

import json
import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from handsdk.config import seed_rig_config
from handsdk.interfaces import ConfigurationError, JointTarget, Observation
from handsdk.rig import Rig
from handsdk.sim.tasks import Outcome, rejudge, run_episode, world_of
from handsdk.skills.base import Skill
from handsdk.skills.grasp import GRASP_FORCE
from handsdk.skills.interpolation import InterpolationSkill
from handsdk.skills.postures import Postures, load_postures, postures_name

if TYPE_CHECKING:
    from handsdk.sim.render import Filmstrip

logger = logging.getLogger(__name__)

# Stage offsets, m (x along the index fingertip, y across it), on the seeds' 2.5 mm grid.
DEMO_OFFSETS = [(0.0, 0.0), (2.5e-3, 0.0), (-2.5e-3, 0.0), (0.0, 2.5e-3), (0.0, -2.5e-3),
                (5e-3, 0.0), (-5e-3, 0.0), (0.0, 5e-3), (0.0, -5e-3)]
SNAPSHOTS = (0.0, 1.0, 2.0, 3.0, 4.0)  # s into the motion


def cell(o: Outcome) -> str:
    """The full judge's verdict (:mod:`handsdk.sim.tasks.grasp_judge`), and where only the
    arrangement fails it, that the contacts alone would have passed."""
    if o.success:
        return "success"
    return o.reason + (" (contacts ok)" if o.extra.get("grasp") and rejudge(o, "contacts").success else "")


def table_head(labels: list[str]) -> str:
    return ("| x mm  | y mm  | " + " | ".join(f"{label:<26}" for label in labels) + " |\n"
            "|------:|------:|" + "|".join(":" + "-" * 27 for _ in labels) + "|")


def table_row(row: list[Outcome]) -> str:
    x, y = row[0].offset[0] * 1e3, row[0].offset[1] * 1e3
    return f"| {x:+5.1f} | {y:+5.1f} | " + " | ".join(f"{cell(o):<26}" for o in row) + " |"


class _Snapshots:
    """Captures the filmstrip at the ``SNAPSHOTS`` instants of a motion (or nothing)."""

    def __init__(self, film: Filmstrip | None) -> None:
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


SkillFactory = Callable[[Rig], Skill]


def demo_controllers(task: str, postures: Postures, learned: bool = True) -> dict[str, SkillFactory]:
    """Interpolation control, the learned skill of ``task`` when its weights ship, and for twist
    and push the shipped correction map."""
    controllers: dict[str, SkillFactory] = {
        "interpolation": lambda rig: InterpolationSkill(postures, period=rig.period)}
    if learned:
        from handsdk.skills import Push, Translate, Twist

        kind = {"twist": Twist, "push": Push, "translate": Translate}[task]
        try:
            skill = kind.pretrained(postures)
        except ConfigurationError as err:
            print(f"(no learned {task}: {err})")
        else:
            controllers[f"learned {skill.architecture}"] = lambda rig: skill
        if task in ("twist", "push"):
            from handsdk.skills.correction_map import CorrectionMapSkill

            controllers["correction map"] = lambda rig: CorrectionMapSkill.pretrained(postures, rig.period)
    return controllers


def named_controllers(names: Sequence[str], postures: Postures) -> dict[str, SkillFactory]:
    """The controllers ``names`` stand for in the vocabulary of every command
    (:func:`handsdk.controllers.resolve_all`), by their labels."""
    from handsdk.controllers import resolve_all

    return {c.label: (lambda rig, c=c: c.make_skill(postures)) for c in resolve_all(names)}  # type: ignore[misc]


def run_demo(out: Path, task: str = "twist", object_name: str = "sphere_40",
             offsets: list[tuple[float, float]] = DEMO_OFFSETS, seed: int = 0,
             learned: bool = True, controllers: Sequence[str] = (),
             watch: Callable[[Rig], None] | None = None) -> list[list[Outcome]]:
    """Run every controller from every offset; returns one row of outcomes per offset.
    ``controllers``: names of the controller vocabulary to run instead of the default ones
    (interpolation, and with ``learned`` the shipped network and correction map). ``watch``
    sees the rig first (a live view, :mod:`handsdk.viz`)."""
    from handsdk.sim.render import Filmstrip, write_png

    out.mkdir(parents=True, exist_ok=True)
    # closed as the evaluations close: each pad pressed to GRASP_FORCE before the stage lets go
    postures = load_postures(postures_name(object_name, task)).pressing_to(GRASP_FORCE)
    factories = named_controllers(controllers, postures) if controllers else demo_controllers(task, postures, learned)
    rows: list[list[Outcome]] = []
    strips: list[np.ndarray] = []
    start = time.perf_counter()
    print(f"handsdk demo: {task} of {object_name} in MuJoCo by {', '.join(factories)};"
          f" {len(offsets)} stage offsets; judged by the full judge (contacts and the fingertips' arrangement)")
    head = table_head(list(factories))
    print(head)
    with Rig.from_config(seed_rig_config(seed=seed)) as rig:
        if watch is not None:
            watch(rig)
        world = world_of(rig)
        try:
            film = Filmstrip(world)
        except Exception as err:
            logger.warning("offscreen rendering unavailable (%s); no filmstrip. Set MUJOCO_GL=egl "
                           "(GPU/EGL) or MUJOCO_GL=osmesa (CPU, needs libosmesa6).", err)
            film = None
        filmed_failure = False
        try:
            for k, (x, y) in enumerate(offsets):
                row = [run_episode(rig, make(rig), postures, task, (x, y, 0.0)) for make in factories.values()]
                rows.append(row)
                print(table_row(row), flush=True)
                # Film the centred grasp, and every controller from the first offset interpolation fails.
                if film is not None and (k == 0 or (not filmed_failure and not row[0].success)):
                    filmed_failure = k > 0
                    for (label, make), outcome in zip(factories.items(), row):
                        if k == 0 and label != "interpolation":
                            continue
                        strips.append(_film(rig, film, make(rig), postures, task, (x, y), label, outcome))
        finally:
            if film is not None:
                film.close()
    picture = out / f"{task}_filmstrip.png"
    if strips:
        write_png(str(picture), strips)
    (out / "outcomes.md").write_text(head + "\n" + "\n".join(table_row(r) for r in rows) + "\n")
    (out / "outcomes.json").write_text(json.dumps(
        {label: [asdict(r[i]) for r in rows] for i, label in enumerate(factories)}, indent=1))
    summary = ", ".join(f"{label} {sum(r[i].success for r in rows)}/{len(rows)}"
                        for i, label in enumerate(factories))
    by_contacts = ", ".join(f"{sum(rejudge(r[i], 'contacts').success for r in rows)}/{len(rows)}"
                            for i in range(len(factories)))
    print(f"succeeded (full judge): {summary}; by the contacts alone: {by_contacts}; "
          f"picture: {picture}; tables: {out / 'outcomes.md'} "
          f"({time.perf_counter() - start:.1f} s)")
    return rows


def _film(rig: Rig, film: Filmstrip, skill: Skill, postures: Postures, task: str,
          offset: tuple[float, float], label: str, outcome: Outcome) -> np.ndarray:
    """Run one trial again (the simulation is deterministic) while capturing its filmstrip."""
    snapshots = _Snapshots(film)
    run_episode(rig, skill, postures, task, (*offset, 0.0), on_start=snapshots.start, on_step=snapshots.step)
    where = ("centred" if offset == (0.0, 0.0)
             else f"offset x {offset[0] * 1e3:+.1f} mm, y {offset[1] * 1e3:+.1f} mm")
    return film.image(f"{task}, {label}, {where}: {cell(outcome)}")
