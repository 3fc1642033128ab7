"""Roll a stick between the index and the Digit-tipped thumb to the gel's centre (seed 003).

The shipped dynamics ensemble and its filtered action set drive the ``RollStick`` skill on the
MuJoCo scene: the stick is put back between the fingertips at a random place (``SEED``), and
the skill rolls it to the centre, one move of 0.3 s at a time, reading the Digit's rendered
image for the contact. Not every start ends at the goal (docs/results.md: 8 of 10).

    MUJOCO_GL=egl .venv/bin/python examples/roll_stick.py [SEED]
"""

from __future__ import annotations

import os
import sys

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np

from handsdk.roll_stick.data import put_back
from handsdk.roll_stick.evaluation import run_skill
from handsdk.roll_stick.scene import RollScene
from handsdk.roll_stick.weights import read_dynamics_card, shipped_dynamics_path
from handsdk.skills.roll_stick import GraspLostError, RollGoal, RollStick


def main() -> None:
    scene = RollScene("stick")
    actions = read_dynamics_card(shipped_dynamics_path()).action_array()
    seed = int(sys.argv[1]) if len(sys.argv) > 1 else 1
    start = put_back(scene, actions, np.random.default_rng(seed))
    print(f"start: contact at y = {start.contact.y:+.2f} mm (strength {start.contact.strength:.2f})")
    skill = RollStick.pretrained(lambda: scene.read().contact, mode="refine", max_moves=6)
    try:
        reason, end = run_skill(scene, skill, RollGoal(0.0, 0.0))
    except GraspLostError as error:
        print(f"lost the grasp: {error}")
        return
    print(f"{reason.value} after {skill.info.steps} steps: contact at x = {end.contact.x:+.2f}, "
          f"y = {end.contact.y:+.2f} mm, {skill.error_mm(end.contact):.2f} mm from the goal")
    scene.close()


if __name__ == "__main__":
    main()
