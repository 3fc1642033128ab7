"""``handsdk replay``: run a controller on a recorded episode and compare with what was sent.

    handsdk replay runs/twist/episode_000003.h5                     # resend the recorded actions
    handsdk replay runs/twist/episode_000003.h5 --controller mypkg.skills:TwistSkill
    handsdk replay runs/twist/episode_000003.h5 --controller pretrained:twist_push --object sphere_40

``--controller`` takes the names of every command that runs a controller (:mod:`handsdk.controllers`);
the ones that run between postures use the ``--object``'s (default sphere_40) for the episode's task.

The episode is served through the replay backends on its recorded time; every command is
logged and compared with the action recorded at the same step (max and RMS difference, rad).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from handsdk.cli._options import (
    add_controller_argument,
    add_object_argument,
    add_postures_arguments,
    add_view_arguments,
    live_view,
)
from handsdk.interfaces.errors import ConfigurationError
from handsdk.skills.base import TASKS


def register(subparsers: Any) -> None:
    p = subparsers.add_parser("replay", help="replay a recorded episode through a controller",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("episode", type=Path)
    add_controller_argument(p, "recorded")
    add_object_argument(p, None)
    add_postures_arguments(p)
    add_view_arguments(p)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from handsdk.cli.record import controller_skill
    from handsdk.controllers import check_name
    from handsdk.data import Episode
    from handsdk.named_rigs import rig_config_of
    from handsdk.replay import ReplayHand
    from handsdk.rig import Rig

    check_name(args.controller)  # before the episode is opened
    recorded = Episode.open(args.episode).require_steps("replay")  # one line for any other file
    if recorded.is_partial:
        print(f"{args.episode.name}: {recorded.state}")
    with live_view(args) as view, Rig.from_config(rig_config_of(args.episode)) as rig:
        view.watch(rig)
        hand = rig.hand
        if not isinstance(hand, ReplayHand):  # a replay rig config always serves one
            raise ConfigurationError(f"{args.episode}: its rig has no replayed hand")
        episode = hand.episode
        task = episode.task if episode.task in TASKS else episode.task_parameter
        skill = controller_skill(args, rig, task)
        obs = rig.observe()
        skill.reset(obs, task=task)
        for _ in range(len(episode.steps)):
            rig.hand.command(skill.step(obs))
            rig.tick()
            obs = rig.observe()
        diff = hand.compare_with_recorded()
    rms = float(np.sqrt(np.mean(diff.error**2))) if diff.error.size else 0.0
    print(f"{args.episode.name}: {len(episode.steps)} steps, {episode.duration:.2f} s, "
          f"controller {args.controller}; against recorded actions: {diff.steps.size} compared, "
          f"max |diff| {diff.max_abs_error:.3g} rad, rms {rms:.3g} rad")
    return 0
