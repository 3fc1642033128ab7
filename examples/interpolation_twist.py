"""Run the interpolation twist on the simulated seeds' rig, step by step, from application code.

    python examples/interpolation_twist.py [x_mm y_mm]

The grasp and the skill's loop run on hardware unchanged, by changing the rig configuration's
``backend`` lines. Only the task is simulation-specific: it places the object by the stage's
ground truth and judges the outcome from it. On hardware, open the hand and bring the object
with the stage instead: ``grasp.open(rig)``, then ``rig.stage.move_to(offset)``.
"""

import sys

from handsdk.config import seed_rig_config
from handsdk.rig import Rig
from handsdk.sim.tasks import PinchTask
from handsdk.skills import Grasp, InterpolationSkill
from handsdk.skills.postures import load_postures

offset = [float(v) / 1000 for v in sys.argv[1:3]] if len(sys.argv) >= 3 else [0.0, 0.0]
postures = load_postures("sphere_40")
task = PinchTask.twist(postures)
grasp = Grasp(postures)
skill = InterpolationSkill(postures)

with Rig.from_config(seed_rig_config(seed=1)) as rig:
    task.place(rig, (*offset, 0.0))               # simulation: the stage holds the object there
    skill.start_from(grasp.run(rig))              # fingers close on it, the stage lets go
    obs = rig.observe()
    skill.reset(obs, task.parameter)
    while not skill.done:
        sent = rig.hand.command(skill.step(obs))  # through the safety layer
        rig.tick()
        obs = rig.observe()
        if skill.info.steps % 100 == 0:
            index = obs.tactile["index"].forces[:, 2].sum()
            print(f"t={obs.time:5.2f} s  progress {skill.info.progress:4.0%}  "
                  f"index normal force {index:5.2f} N  index j1 target {sent.positions[1]:+.3f} rad")
    outcome = task.judge(rig, (*offset, 0.0), skill.info.steps, skill.name)
    print(f"outcome: {outcome.reason} (skill: {skill.info.reason.value})")
