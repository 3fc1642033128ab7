"""The learned twist on the simulated seeds' rig, beside interpolation control, from application code.

    python examples/learned_twist.py [x_mm y_mm] [--task twist|push|translate] [--work DIR]

1. If the package ships weights for the task, ``Twist.pretrained()`` (``Push``, ``Translate``)
   runs them.
2. Otherwise it collects a few demonstrations (``handsdk.demonstrations.run.collect``, what
   ``handsdk collect`` runs), trains a tiny controller for a few epochs
   (``handsdk.training.run.train``: a CNN-LSTM for twist and push, seed 001's CNN for translate)
   and runs that; a network trained for seconds on a handful of trials shows the loop working,
   not a skill that succeeds.
3. If that is not possible either, it runs interpolation control and says why.

The grasp and the skill loop are the same on hardware: only the rig configuration and the task
(placing the object by the stage's ground truth, judging the outcome from it) change.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import torch

from handsdk.config import seed_rig_config
from handsdk.demonstrations.run import CollectRun, collect
from handsdk.interfaces.errors import ConfigurationError
from handsdk.rig import Rig
from handsdk.sim.tasks import PinchTask
from handsdk.skills import Grasp, InterpolationSkill, LearnedSkill, Push, Skill, Translate, Twist
from handsdk.skills.grasp import GRASP_FORCE
from handsdk.skills.postures import Postures, load_postures, postures_name
from handsdk.training.run import TrainRun, train

SKILLS: dict[str, type[Twist | Push | Translate]] = {"twist": Twist, "push": Push, "translate": Translate}
# small networks that train in seconds
TINY = {"seed002-III": {"conv_channels": [4, 8], "tactile_fc": [32, 20], "hidden": [32, 32], "lstm_size": 32},
        "seed001-I": {"conv_channels": [4, 8], "tactile_fc": [32, 20], "hidden": [32, 32]}}


def tiny_skill(work: Path, task: str, postures: Postures) -> LearnedSkill:
    """Collect 4 demonstrations of the task (twist and push for the CNN-LSTM, which serves both)
    and train a small network on them for a few epochs."""
    cls = SKILLS[task]
    episodes, trained = work / "episodes", work / "train"
    tasks = ["translate"] if task == "translate" else ["twist", "push"]
    print(f"collecting demonstrations into {episodes} ...")
    collect(CollectRun(out=episodes, tasks=tuple(tasks), trials=4, quiet=True))
    arch = cls.architecture_hint
    print(f"training a tiny {arch} into {trained} ...")
    train(TrainRun(data=tuple(episodes / t for t in tasks), arch=arch, training={"epochs": 3}, val_fraction=0.25,
                   model_args=TINY[arch], out=trained, quiet=True))
    return cls.from_checkpoint(trained / arch, postures)


def choose_skill(work: Path, task: str, postures: Postures) -> Skill:
    try:
        skill = SKILLS[task].pretrained(postures)
        print(f"using the shipped controller ({skill.architecture})")
        return skill
    except ConfigurationError as err:
        print(f"no shipped weights: {err}")
    try:
        return tiny_skill(work, task, postures)
    except (ConfigurationError, OSError, RuntimeError) as err:
        print(f"could not train a controller here ({err}); falling back to interpolation control")
        return InterpolationSkill(postures)


def run(skill: Skill, task: str, postures: Postures, offset: tuple[float, float, float]) -> str:
    """One trial: the stage places the object, the fingers close (pressing each pad on to the
    postures' grasp force), the skill runs closed loop from the grasp so reached."""
    pinch = PinchTask(postures, task)  # simulation: places the object, judges by ground truth
    with Rig.from_config(seed_rig_config(seed=1)) as rig:
        pinch.place(rig, offset)
        skill.start_from(Grasp(postures).run(rig))
        obs = rig.observe()
        skill.reset(obs, task=task)
        while not skill.done:
            sent = rig.hand.command(skill.step(obs))  # every target goes through the safety layer
            rig.tick()
            obs = rig.observe()
            if skill.info.steps % 100 == 0:
                print(f"  {skill.name:>13} t={skill.info.steps * 0.01:4.1f} s  index j1 target"
                      f" {sent.positions[1]:+.3f} rad  index normal force"
                      f" {obs.tactile['index'].forces[:, 2].sum():5.2f} N")
        outcome = pinch.judge(rig, offset, skill.info.steps, skill.name)
    return f"{outcome.reason} (skill says: {skill.info.reason.value})"


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("offset_mm", nargs="*", type=float, default=[2.5, 0.0], help="x y, mm")
    parser.add_argument("--task", choices=sorted(SKILLS), default="twist")
    parser.add_argument("--work", type=Path, default=None, help="folder for episodes and weights")
    args = parser.parse_args()
    torch.set_num_threads(1)
    offset = (args.offset_mm[0] / 1000, args.offset_mm[1] / 1000 if len(args.offset_mm) > 1 else 0.0, 0.0)
    # closed as handsdk eval closes: each pad pressed to GRASP_FORCE before the stage lets go
    postures = load_postures(postures_name("sphere_40", args.task)).pressing_to(GRASP_FORCE)
    work = args.work or Path(tempfile.mkdtemp(prefix=f"handsdk_learned_{args.task}_"))
    learned = choose_skill(work, args.task, postures)
    results = [(skill.name, run(skill, args.task, postures, offset))
               for skill in (learned, InterpolationSkill(postures))]
    print(f"offset {offset[0] * 1e3:+.1f}, {offset[1] * 1e3:+.1f} mm:")
    for name, result in results:
        print(f"  {name:>13}: {result}")
