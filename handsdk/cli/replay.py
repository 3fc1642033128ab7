"""``handsdk replay``: run a controller on a recorded episode and compare with what was sent.

    handsdk replay runs/twist/episode_000003.h5                     # resend the recorded actions
    handsdk replay runs/twist/episode_000003.h5 --controller mypkg.skills:TwistSkill

The episode is served through the replay backends on its recorded time; every command is
logged and compared with the action recorded at the same step (max and RMS difference, rad).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np


def register(subparsers: Any) -> None:
    p = subparsers.add_parser("replay", help="replay a recorded episode through a controller",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("episode", type=Path)
    p.add_argument("--controller", default="recorded", help="recorded | hold | sine | module:attr")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from handsdk.cli.record import build_rig, load_controller

    with build_rig(str(args.episode)) as rig:
        episode = rig.hand.episode
        policy = load_controller(args.controller, rig, episode.task_parameter)
        for _ in range(len(episode.steps)):
            rig.hand.command(policy(rig.observe()))
            rig.tick()
        diff = rig.hand.compare_with_recorded()
    rms = float(np.sqrt(np.mean(diff.error**2))) if diff.error.size else 0.0
    print(f"{args.episode.name}: {len(episode.steps)} steps, {episode.duration:.2f} s, "
          f"controller {args.controller}; against recorded actions: {diff.steps.size} compared, "
          f"max |diff| {diff.max_abs_error:.3g} rad, rms {rms:.3g} rad")
    return 0
