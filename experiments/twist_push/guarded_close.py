"""Experiment (docs/measurements.md item 19), not part of the SDK: ``handsdk eval`` with a
contact-guarded close.

After the fingers close on the start posture, with the stage still holding the object, index j1
and thumb j2 each flex on in 0.0025 rad steps (5 control steps apart, at most 16) until their
pad's taxels read more than ``F`` N of normal force in all; then the stage lets go, and the skill
interpolates from the start so reached instead of the designed one. Where the solved start
already touches, nothing changes.

    F=0.05 MUJOCO_GL=egl python experiments/twist_push/guarded_close.py --controller pretrained:twist_push \
        --tasks push --trials 0 --grid --out gg

It patches the episode's grasp from outside; a supported version would have the grasp return
the start it reached and the skills interpolate from it (``Skill.reset``).
"""

import dataclasses
import os
import sys

import handsdk.evaluation.episode as episode
import handsdk.evaluation.protocols as protocols
from handsdk.cli import main
from handsdk.evaluation.posture_design import CLOSING_JOINTS
from handsdk.interfaces import JointTarget

FORCE = float(os.environ.get("F", "0.05"))  # N of normal force per pad
STEP, SETTLE, MOST = 0.0025, 5, 16  # rad per step, control steps between, steps at most
solved_grasp, solved_run = episode.grasp, episode.run_episode


def guard(rig, start):  # type: ignore[no-untyped-def]
    """Flex ``start`` in place until both pads press; returns nothing."""
    for _ in range(MOST):
        obs = rig.observe()
        light = [float(obs.tactile[pad].forces[:, 2].sum()) < FORCE for pad in ("index", "thumb")]
        if not any(light):
            return
        for joint, flex in zip(CLOSING_JOINTS, light):
            start[joint] += STEP if flex else 0.0
        for _ in range(SETTLE):
            rig.hand.command(JointTarget(start))
            rig.tick()


def guarded_run(rig, skill, postures, task="twist", offset=(0.0, 0.0, 0.0), **kw):  # type: ignore[no-untyped-def]
    start = postures.start.copy()
    reached = dataclasses.replace(postures, start=start)  # the grasp holds ``start`` after the stage lets go

    def grasp(rig, postures, offset, close_time=0.5, settle_time=0.3):  # type: ignore[no-untyped-def]
        release = rig.stage.release
        rig.stage.release = lambda: (guard(rig, start), release())
        try:
            solved_grasp(rig, reached, offset, close_time, settle_time)
        finally:
            del rig.stage.release
        skill.postures = dataclasses.replace(skill.postures, start=start.copy())

    episode.grasp = grasp
    try:
        return solved_run(rig, skill, postures, task, offset, **kw)
    finally:
        episode.grasp = solved_grasp


if __name__ == "__main__":
    protocols.run_episode = guarded_run
    sys.exit(main(["eval", "--quiet", *sys.argv[1:]]))
