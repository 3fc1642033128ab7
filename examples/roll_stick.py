"""Roll a stick between the index and the Digit-tipped thumb to the gel's centre (seed 003).

The shipped dynamics ensemble and its filtered action set drive the ``RollStick`` skill on the
MuJoCo scene: the stick is put ~5 mm off the centre, and the skill moves it back, one move of
0.3 s at a time, reading the Digit's rendered image for the contact.

    MUJOCO_GL=egl .venv/bin/python examples/roll_stick.py
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from handsdk.roll_stick.evaluation import run_skill
from handsdk.roll_stick.scene import RollScene
from handsdk.roll_stick.weights import read_dynamics_card, shipped_dynamics_path
from handsdk.skills.roll_stick import RollGoal, RollStick


def main() -> None:
    scene = RollScene("stick")
    actions = read_dynamics_card(shipped_dynamics_path()).action_array()
    start = scene.place(actions[0], y=0.005)
    print(f"start: contact at y = {start.contact.y:+.2f} mm (strength {start.contact.strength:.2f})")
    skill = RollStick.pretrained(lambda: scene.read().contact, mode="one-step", max_moves=6)
    reason, end = run_skill(scene, skill, RollGoal(0.0, 0.0))
    print(f"{reason.value} after {skill.info.steps} steps: contact at x = {end.contact.x:+.2f}, "
          f"y = {end.contact.y:+.2f} mm, {skill.error_mm(end.contact):.2f} mm from the goal")
    scene.close()


if __name__ == "__main__":
    main()
