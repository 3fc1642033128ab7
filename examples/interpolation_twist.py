"""Run the interpolation twist on the simulated seeds' rig, step by step, from application code.

    python examples/interpolation_twist.py [x_mm y_mm]

The same loop runs on hardware by changing the rig configuration's ``backend`` lines; only the
grasp phase (placing the object) is simulation-specific here.
"""

import sys

from handsdk.config import seed_rig_config
from handsdk.evaluation.episode import grasp, world_of
from handsdk.evaluation.outcome import judge
from handsdk.rig import Rig
from handsdk.skills.interpolation import InterpolationSkill
from handsdk.skills.postures import load_postures

offset = [float(v) / 1000 for v in sys.argv[1:3]] if len(sys.argv) >= 3 else [0.0, 0.0]
postures = load_postures("sphere_40")
skill = InterpolationSkill(postures)

with Rig.from_config(seed_rig_config(seed=1)) as rig:
    grasp(rig, postures, (*offset, 0.0))          # stage places the object, fingers close
    obs = rig.observe()
    skill.reset(obs, task="twist")
    while not skill.done:
        sent = rig.hand.command(skill.step(obs))  # through the safety layer
        rig.tick()
        obs = rig.observe()
        if skill.info.steps % 100 == 0:
            index = obs.tactile["index"].forces[:, 2].sum()
            print(f"t={obs.time:5.2f} s  progress {skill.info.progress:4.0%}  "
                  f"index normal force {index:5.2f} N  index j1 target {sent.positions[1]:+.3f} rad")
    outcome = judge(world_of(rig), postures, -1.0, (*offset, 0.0), skill.info.steps, skill.name)
    print(f"outcome: {outcome.reason}")
