"""Which physical parameters decide whether interpolation control drops an off-centre object
(issue 39, item 3): one parameter at a time, from the world as built, at the offsets of the
2.5 mm grid's +-5 mm ring, each trial judged by the full judge against the centred reference
trial *of the same physics* (:mod:`handsdk.sim.tasks.grasp_judge`).

Each value names its source: a measured value where one exists (seed 001 Table IV's object
masses; the Allegro drivers' PD gains, /work/shared/reference/allegro.md Sec. 2.2), "none" where
none does (the skin's friction and compliance: neither the seeds nor the reference measure them).
Nothing here changes the world the evaluations run in::

    .venv/bin/python scripts/fidelity_study.py --out /tmp/fidelity        # markdown table + JSON
    .venv/bin/python scripts/fidelity_study.py --only mass --tasks twist   # one parameter
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from handsdk.config import seed_rig_config
from handsdk.hands import allegro
from handsdk.rig import Rig
from handsdk.sim.config import ObjectConfig
from handsdk.sim.tasks import Outcome, PinchTask, run_episode, world_of
from handsdk.sim.tasks.grasp_judge import FAILURES, Arrangement, arrangement, measures_of, verdict
from handsdk.skills.grasp import GRASP_FORCE
from handsdk.skills.interpolation import InterpolationSkill
from handsdk.skills.postures import Postures, load_postures

ModelPatch = Callable[[mujoco.MjModel], None]
RING_MM = 5.0  # the +-5 mm ring of the 2.5 mm grid: corners and edge midpoints


@dataclass(frozen=True)
class Variant:
    """One value of one parameter: the object it is tried on and what it changes in the model."""

    parameter: str
    value: str
    source: str
    obj: ObjectConfig = field(default_factory=ObjectConfig)
    patch: ModelPatch | None = None


def _pads(model: mujoco.MjModel) -> list[int]:
    return [i for i in range(model.ngeom) if model.geom(i).name in ("index_pad", "thumb_pad")]


def pad_friction(mu: float) -> ModelPatch:
    def patch(model: mujoco.MjModel) -> None:
        model.geom_friction[_pads(model), 0] = mu
    return patch


def pad_time_constant(seconds: float) -> ModelPatch:
    """The skin's contact spring (solref time constant): longer is softer."""
    def patch(model: mujoco.MjModel) -> None:
        model.geom_solref[_pads(model), 0] = seconds
    return patch


def pd_gains(kp_pwm: Sequence[float], kd_pwm: Sequence[float]) -> ModelPatch:
    """Index and thumb PD gains in PWM counts per rad (and per rad/s), as the drivers state them."""
    scale = allegro.DUTY_TO_NEWTON_METRE / allegro.PWM_FULL_SCALE

    def patch(model: mujoco.MjModel) -> None:
        for finger, joints in (("index", allegro.INDEX), ("thumb", allegro.THUMB)):
            for k, _ in enumerate(joints):
                a = model.actuator(f"{finger}_{k}_act").id
                kp, kd = kp_pwm[k + (4 if finger == "thumb" else 0)], kd_pwm[k + (4 if finger == "thumb" else 0)]
                model.actuator_gainprm[a, 0] = kp * scale
                model.actuator_biasprm[a, 1:3] = (-kp * scale, -kd * scale)
    return patch


ROS2_KP = (500, 800, 900, 500, 1000, 700, 600, 600)  # index j0-3, thumb j0-3; ROS2 pd_gains.yaml (x1200)
ROS2_KD = (25, 50, 55, 40, 50, 50, 50, 40)
BUILT = "the world as built"

VARIANTS = [
    Variant("mass", "4 g", f"{BUILT}; seed 001 Table IV's lightest daily object (45 mm, 4 g)"),
    Variant("mass", "11 g", "seed 001 Table IV's heaviest (tomato, 52 mm, 11 g)", ObjectConfig(mass=0.011)),
    Variant("mass", "1 g", "none measured: a 40 mm sphere of 30 kg/m^3 foam", ObjectConfig(mass=0.001)),
    Variant("pad friction", "0.8", "none measured (the world's 1.2 is not measured either)", patch=pad_friction(0.8)),
    Variant("pad friction", "1.6", "none measured", patch=pad_friction(1.6)),
    Variant("object friction", "0.5", "none measured (ObjectConfig.friction)", ObjectConfig(friction=0.5)),
    Variant("pad solref", "5 ms", "none measured (the world's 2 ms: the shortest the 1 ms step allows)",
            patch=pad_time_constant(0.005)),
    Variant("pad solref", "10 ms", "none measured", patch=pad_time_constant(0.010)),
    Variant("PD stiffness", "ROS2 gains", "ROS2 pd_gains.yaml (reference/allegro.md 2.2); the world: ROS4 4000",
            patch=pd_gains(ROS2_KP, ROS2_KD)),
]


def ring(half_mm: float = RING_MM) -> list[tuple[float, float, float]]:
    h = half_mm / 1000
    return [(x * h, y * h, 0.0) for x in (-1, 0, 1) for y in (-1, 0, 1) if (x, y) != (0, 0)]


def trial(variant: Variant, postures: Postures, task: float, offset: tuple[float, float, float]) -> Outcome:
    """Interpolation from ``offset`` in the variant's world; the outcome's measures lack the
    reference (the caller's centred trial of the same physics gives it)."""
    with Rig.from_config(seed_rig_config(seed=0, object=variant.obj.model_dump())) as rig:
        if variant.patch is not None:
            variant.patch(world_of(rig).model)
        pinch = PinchTask(postures, task, judge="contacts", measure_reference=False)
        outcome = run_episode(rig, InterpolationSkill(postures, period=rig.period), postures, pinch, offset)
        if offset == (0.0, 0.0, 0.0):
            outcome.extra["arrangement"] = arrangement(world_of(rig))
        return outcome


def study(variant: Variant, postures: Postures, task: float, offsets: Sequence[tuple[float, float, float]]
          ) -> dict[str, object]:
    """The variant's failures over ``offsets`` by the full judge's first failed criterion."""
    centred = trial(variant, postures, task, (0.0, 0.0, 0.0))
    reference: Arrangement | None = centred.extra.get("arrangement")
    row: dict[str, object] = {"parameter": variant.parameter, "value": variant.value, "source": variant.source,
                              "task": task, "offsets": len(offsets), "centred": centred.reason}
    if centred.dropped or reference is None:
        return {**row, "note": "the centred reference trial dropped the object"}
    contacts = np.array(centred.final_contacts, dtype=float)
    same_physics = dataclasses.replace(postures, final_contacts={**postures.final_contacts, task: contacts})
    failures = dict.fromkeys(("no grasp", *FAILURES), 0)
    successes = 0
    for offset in offsets:
        outcome = trial(variant, same_physics, task, offset)
        measured = measures_of(outcome)
        if not outcome.grasped or measured is None:
            failures["no grasp"] += 1
            continue
        judged = verdict(dataclasses.replace(measured, reference=reference), "full")
        successes += judged.success
        if judged.failure is not None:
            failures[judged.failure] += 1
    return {**row, "successes": successes, "failures": failures}


def render(rows: Sequence[dict[str, object]]) -> str:
    head = ["parameter", "value", "task", "full-judge successes", "drops", "wrong contacts", "wrong arrangement",
            "joint on a limit", "no grasp", "source"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        f = r.get("failures") or {}
        task = "twist" if r["task"] == -1.0 else "push"
        cells = [r["parameter"], r["value"], task, f"{r.get('successes', '-')}/{r['offsets']}",
                 *(f.get(k, "-") for k in ("dropped", "contacts", "arrangement", "joint limit", "no grasp")),  # type: ignore[attr-defined]
                 r.get("note", r["source"])]
        lines.append("| " + " | ".join(str(c) for c in cells) + " |")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--tasks", nargs="+", default=["twist", "push"], choices=["twist", "push"])
    parser.add_argument("--only", nargs="+", default=None, help="parameters to vary (default: all)")
    parser.add_argument("--ring-mm", type=float, default=RING_MM, help="half-width of the offsets' ring")
    parser.add_argument("--out", type=Path, default=None, help="write fidelity.md and fidelity.json here")
    args = parser.parse_args(argv)
    postures = load_postures("sphere_40").pressing_to(GRASP_FORCE)
    variants = [v for v in VARIANTS if args.only is None or v.parameter in args.only]
    rows = []
    for variant in variants:
        for task in (-1.0 if t == "twist" else 1.0 for t in args.tasks):
            rows.append(study(variant, postures, task, ring(args.ring_mm)))
            print(render(rows[-1:]).splitlines()[-1], flush=True)
    table = render(rows)
    print(table)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "fidelity.md").write_text(table + "\n")
        (args.out / "fidelity.json").write_text(json.dumps(rows, indent=1, default=str) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
