"""``handsdk view``: a recorded episode in rerun, every device's samples on one timeline.

    handsdk view runs/twist/episode_000003.h5                  # opens a rerun viewer
    handsdk view runs/twist/episode_000003.h5 --save ep3.rrd   # writes a recording (rerun ep3.rrd opens it)

Joints, targets, taxel maps (images and tensors), F/T arrows, the stage and camera images, each
at its own recorded timestamps (:mod:`handsdk.viz.rerun_log`). Needs rerun-sdk (``[viz]``).
Live rigs: ``--view`` (MuJoCo's viewer) and ``--rerun`` on demo, eval, record and replay.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any


def register(subparsers: Any) -> None:
    p = subparsers.add_parser("view", help="show a recorded episode in rerun (or save a .rrd)", description=__doc__,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("episode", type=Path)
    p.add_argument("--save", type=Path, default=None, metavar="FILE.rrd",
                   help="write the recording to FILE.rrd instead of opening a viewer")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from handsdk.data import Episode
    from handsdk.interfaces.errors import ConfigurationError
    from handsdk.viz.rerun_log import RerunLog, entity_paths, log_episode
    from handsdk.viz.viewer import display_available

    episode = Episode.open(args.episode).require_steps("view")
    if args.save is None and not display_available():
        raise ConfigurationError("no display to open a rerun viewer on: --save FILE.rrd writes the recording")
    log = RerunLog(save=args.save, spawn=args.save is None)
    log_episode(episode, log)
    log.close()
    if args.save is not None:
        print(f"{args.episode.name}: {episode.state}; {len(entity_paths(args.save))} entities in {args.save}")
    return 0
