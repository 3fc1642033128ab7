"""Seed 000's demonstrations (Sec. III-B, IV-A): the glove's simulated operator performs the motion
while the stage places the object at a random position on the fingertips; spheres and cylinders of
20, 40 and 60 mm (Fig. 4); each trial kept as an episode in the standard format, its outcome (judged
as the seed judges the final grasp) in the episode's metadata, so training can keep the successes.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from handsdk.data.recorder import Recorder
from handsdk.interfaces.glove import cyberglove_22
from handsdk.rig import Rig
from handsdk.sim.config import ObjectConfig
from handsdk.sim.glove_operator import SimulatedOperator
from handsdk.sim.tasks.twendy_regrasp import RegraspPostures, regrasp_postures, regrasp_rig, run_regrasp_trial
from handsdk.teleop.skill import GloveTeleoperation
from handsdk.teleop.twendy_glove import SEED000_MAPPING

# Seed 000 Fig. 4: 2 shapes x 3 diameters for training.
TRAINING_OBJECTS: tuple[tuple[str, float], ...] = tuple(
    (shape, size) for shape in ("sphere", "cylinder") for size in (0.02, 0.04, 0.06))
OBJECT_MASS = 0.02  # kg, as the TWENDY-ONE demo's objects
PLACEMENT_MM = 5.0  # the stage's random placement, uniform +-5 mm in x and y (the demo's off-centre starts)
OPERATOR_DURATION = 3.0  # s, the operator's motion (seed 000 Sec. VI-B: "lasted for about 3 seconds")


@dataclass(frozen=True)
class GatherReport:
    trials: int
    successes: int
    by_object: dict[str, tuple[int, int]]  # "sphere 40mm" -> (successes, trials)
    wall_s: float


def object_label(shape: str, size: float) -> str:
    return f"{shape} {size * 1e3:.0f}mm"


def random_offset(rng: np.random.Generator, reach_mm: float = PLACEMENT_MM) -> tuple[float, float, float]:
    """Where the stage puts the object off the start pinch's centre (m, stage frame x, y)."""
    x, y = rng.uniform(-reach_mm, reach_mm, 2) * 1e-3
    return float(x), float(y), 0.0


def gather(out: Path, trials_per_object: int, objects: Sequence[tuple[str, float]] = TRAINING_OBJECTS,
           seed: int = 0, budget_s: float | None = None) -> GatherReport:
    """Record ``trials_per_object`` glove-teleoperated trials of each object into ``out``, the
    objects taken in turn so a time ``budget_s`` (wall) cuts every object alike."""
    rng = np.random.default_rng(seed)
    started = time.monotonic()
    counts = {object_label(s, d): [0, 0] for s, d in objects}
    for round_ in range(trials_per_object):
        if budget_s is not None and time.monotonic() - started > budget_s:
            break
        for k, (shape, size) in enumerate(objects):
            ok = _one_trial(out, shape, size, random_offset(rng), seed=seed * 100_000 + round_ * 100 + k)
            counts[object_label(shape, size)][0] += ok
            counts[object_label(shape, size)][1] += 1
    total = sum(c[1] for c in counts.values())
    return GatherReport(total, sum(c[0] for c in counts.values()),
                        {k: (v[0], v[1]) for k, v in counts.items()}, time.monotonic() - started)


def _one_trial(out: Path, shape: str, size: float, offset: tuple[float, float, float], seed: int) -> bool:
    postures = regrasp_postures(shape, size)
    obj = ObjectConfig(shape=shape, size=size, mass=OBJECT_MASS)
    with regrasp_rig(obj, seed=seed) as rig, Recorder(rig, out, progress=False) as recorder:
        world = rig.hand.world  # type: ignore[attr-defined]
        operator = SimulatedOperator("glove", cyberglove_22(), rig.hand.spec, SEED000_MAPPING,
                                     postures.start, postures.goal, OPERATOR_DURATION, clock=world, seed=seed)
        operator.connect()

        def teleoperation(p: RegraspPostures) -> GloveTeleoperation:
            operator.new_trial()
            return GloveTeleoperation(operator, SEED000_MAPPING, rig.hand.spec, p.start,
                                      duration=operator.delay + operator.trial_duration + 0.5)

        try:
            with recorder.episode(task="regrasp", controller="glove_teleoperation", object=obj,
                                  stage_offset=offset, size_m=size, shape=shape) as episode:

                def record(r: Rig, k: int) -> None:
                    episode.record(r.observe(), r.hand.last_sent)

                outcome = run_regrasp_trial(rig, postures, offset, teleoperation, on_step=record)
                episode.outcome = outcome
        finally:
            operator.close()
    return outcome.success
