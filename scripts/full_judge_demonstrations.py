"""How far demonstrations meet the full judge (issue 39, item 4): at the offsets of the 2.5 mm
grid's ring where interpolation control fails the full judge, the adaptive demonstrator with the
contacts and grip as its objective (``arrangement_weight=0``, the objective before the full
judge) against the one whose objective also holds the arrangement and the joint margins
(``arrangement_weight=ARRANGEMENT_WEIGHT``), both trying until a try passes the full judge with
its contacts within the aim (the objective is all that differs); and the contact servo, which
corrects during the motion (:class:`~handsdk.demonstrations.demonstrator.ContactServo`, one
pass; ``servo-margin``: its targets kept ``MARGIN_AIM`` inside the joint limits). All see the
true object position; each offset's returned try is judged by the full judge::

    .venv/bin/python scripts/full_judge_demonstrations.py                 # ring of +-5 mm, twist and push
    .venv/bin/python scripts/full_judge_demonstrations.py --ring-mm 2.5 --tries 6 --demonstrators servo
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from handsdk.config import seed_rig_config
from handsdk.demonstrations.demonstrator import (
    ARRANGEMENT_WEIGHT,
    MARGIN_AIM,
    AdaptiveDemonstrator,
    ContactServo,
    ServoGains,
    ServoReference,
)
from handsdk.rig import Rig
from handsdk.sim.tasks import run_episode
from handsdk.skills.base import PUSH, TWIST
from handsdk.skills.grasp import GRASP_FORCE
from handsdk.skills.interpolation import InterpolationSkill
from handsdk.skills.postures import load_postures

sys.path.insert(0, str(Path(__file__).parent))
from fidelity_study import ring  # the same offsets as the fidelity study

LABELS = {"contacts": "contacts and grip", "arrangement": "with arrangement", "servo": "contact servo",
          "servo-margin": "contact servo, targets 0.04 rad inside the limits"}


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--tasks", nargs="+", default=["twist", "push"], choices=["twist", "push"])
    parser.add_argument("--ring-mm", type=float, default=5.0)
    parser.add_argument("--tries", type=int, default=8, help="tries per offset and demonstrator")
    parser.add_argument("--demonstrators", nargs="+", default=list(LABELS), choices=list(LABELS))
    parser.add_argument("--out", type=Path, default=None, help="write demonstrations.json here")
    args = parser.parse_args(argv)
    postures = load_postures("sphere_40").pressing_to(GRASP_FORCE)
    adaptive = {"contacts": AdaptiveDemonstrator(postures, tries=args.tries, arrangement_weight=0.0, judge="full"),
                "arrangement": AdaptiveDemonstrator(postures, tries=args.tries, arrangement_weight=ARRANGEMENT_WEIGHT,
                                                   judge="full")}
    demonstrators = {LABELS[d]: d for d in args.demonstrators}
    records = []
    with Rig.from_config(seed_rig_config(seed=0)) as rig:
        for name in args.tasks:
            task = TWIST if name == "twist" else PUSH
            servos = {"servo", "servo-margin"} & set(args.demonstrators)
            servo = ServoReference.measure(rig, postures, task) if servos else None
            for offset in ring(args.ring_mm):
                plain = run_episode(rig, InterpolationSkill(postures, period=rig.period), postures, task, offset)
                if plain.success or not plain.grasped:
                    continue
                record = {"task": name, "offset_mm": [round(v * 1e3, 2) for v in offset[:2]],
                          "interpolation": plain.reason}
                for label, kind in demonstrators.items():
                    if servo is not None and kind in servos:
                        gains = ServoGains(joint_margin=MARGIN_AIM if kind == "servo-margin" else 0.0)
                        skill = ContactServo.for_rig(rig, postures, task, gains, reference=servo)
                        record[label] = run_episode(rig, skill, postures, task, offset).reason
                    else:
                        record[label] = adaptive[kind].demonstrate(rig, task, offset).outcome.reason
                records.append(record)
                print(json.dumps(record), flush=True)
    print("| task | offsets where interpolation fails (full judge) | " + " | ".join(
        f"{label}: passes the full judge" for label in demonstrators) + " |")
    print("|---|---|" + "---|" * len(demonstrators))
    for name in args.tasks:
        got = [r for r in records if r["task"] == name]
        print(f"| {name} | {len(got)} | " + " | ".join(
            str(sum(r[label] == "success" for r in got)) for label in demonstrators) + " |")
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "demonstrations.json").write_text(json.dumps(records, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
