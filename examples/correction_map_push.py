"""The shipped correction map against interpolation control, on a push from an off-centre grasp.

    python examples/correction_map_push.py [x_mm y_mm]     (default: -5 0, towards the pads' base)

The map locates the object once, from the start grasp's taxels, F/T and joints, then runs the
motion the demonstrations used for that offset (``handsdk.skills.correction_map``). Interpolation
control runs the same designed motion from anywhere.

Each outcome is printed by both judges: the contacts alone (where the object ends on each pad)
and the seeds' full judge (the contacts and how the fingertips stand to each other at the end,
no joint on a limit; ``handsdk.sim.tasks.grasp_judge``). The map corrects the contacts; the
arrangement it ends in is another matter (docs/results.md, "The full judge").
"""

import sys

from handsdk.config import seed_rig_config
from handsdk.rig import Rig
from handsdk.sim.tasks import rejudge, run_episode
from handsdk.skills.correction_map import CorrectionMapSkill
from handsdk.skills.interpolation import InterpolationSkill
from handsdk.skills.postures import load_postures

x_mm, y_mm = (float(v) for v in sys.argv[1:3]) if len(sys.argv) >= 3 else (-5.0, 0.0)
offset = (x_mm / 1000, y_mm / 1000, 0.0)
postures = load_postures("sphere_40")
correction_map = CorrectionMapSkill.pretrained(postures)
skills = {"interpolation": InterpolationSkill(postures), "correction map": correction_map}

with Rig.from_config(seed_rig_config(seed=1)) as rig:
    for label, skill in skills.items():
        outcome = run_episode(rig, skill, postures, "push", offset)  # grasp, then the skill's loop
        contacts = rejudge(outcome, "contacts")
        print(f"{label:15s} contacts judge: {contacts.reason}; full judge: {outcome.reason}")
located = correction_map.located
if located is not None:
    print(f"the map located the object at x {located[0] * 1e3:+.1f} mm, y {located[1] * 1e3:+.1f} mm "
          f"(stage put it at {x_mm:+.1f}, {y_mm:+.1f}), size {located[2] * 1e3:.0f} mm")
