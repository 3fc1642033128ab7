"""``handsdk dataset info``: what a folder of episodes holds, and a plot of one;
``handsdk dataset export``: episodes in LeRobot's dataset layout (:mod:`handsdk.data.export_lerobot`).

    handsdk dataset info runs/twist                       # episodes, durations, rates, outcomes
    handsdk dataset info runs/twist --plot ep3.png --episode 3
    handsdk dataset export --format lerobot runs/twist runs/push --out lerobot/pinch
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any


def register(subparsers: Any) -> None:
    p = subparsers.add_parser("dataset", help="inspect recorded episodes", description=__doc__,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="dataset_command", required=True, metavar="COMMAND")
    info = sub.add_parser("info", help="episodes, durations, rates, outcomes; optional PNG plot")
    info.add_argument("path", type=Path, help="a folder of episodes or one episode file")
    info.add_argument("--plot", type=Path, help="write a PNG of one episode's joints, forces, taxels")
    info.add_argument("--episode", type=int, default=0, help="which episode to plot (position in the list)")
    info.set_defaults(handler=run_info)
    export = sub.add_parser("export", help="write episodes in another tool's dataset layout (LeRobot)",
                            description="Write episodes as a LeRobot dataset (v3.0: parquet frames, H.264 videos,"
                                        " meta/info.json with each feature's dtype, shape and names) at one frame"
                                        " rate; each frame holds every stream's newest sample at or before it.")
    export.add_argument("episodes", type=Path, nargs="+", metavar="EPISODES", help="episode files or folders of them")
    export.add_argument("--format", required=True, choices=["lerobot"], help="the dataset layout")
    export.add_argument("--out", required=True, type=Path, help="a new folder for the dataset")
    export.add_argument("--fps", type=int, default=None, help="frame rate (default: the control rate)")
    export.set_defaults(handler=run_export)


def run_info(args: argparse.Namespace) -> int:
    from handsdk.data import Episode, EpisodeFormatError, episode_paths
    from handsdk.data.plot import plot_episode
    from handsdk.interfaces.errors import ConfigurationError

    paths = episode_paths(args.path)
    if not paths:
        print(f"no episodes in {args.path}")
        return 1
    if not 0 <= args.episode < len(paths):
        raise ConfigurationError(f"--episode {args.episode} is out of range: {args.path} holds "
                                 f"{len(paths)} episode files (0 to {len(paths) - 1})")
    total, unreadable = 0.0, 0
    for path in paths:  # every file, a damaged one marked, not the end of the listing
        try:
            ep = Episode.open(path)
        except EpisodeFormatError as err:
            unreadable += 1
            print(f"{path.name}: UNREADABLE: {err}")
            continue
        total += ep.duration
        rates = ", ".join(f"{p} {s.rate_hz:.0f} Hz" for p, s in ep.streams.items())
        outcome = ep.outcome or "-"
        print(f"{path.name}: {ep.state}, task {ep.task or '-'} ({ep.task_parameter:+g}), "
              f"outcome {outcome}; {rates}")
    print(f"{len(paths)} episodes ({unreadable} unreadable), {total:.2f} s in all")
    if args.plot is not None:
        chosen = Episode.open(paths[args.episode]).require_steps("plot")
        print(f"plot: {plot_episode(chosen, args.plot)}")
    return 1 if unreadable else 0


def run_export(args: argparse.Namespace) -> int:
    from handsdk.data import episode_paths
    from handsdk.data.export_lerobot import export_lerobot
    from handsdk.interfaces.errors import ConfigurationError

    paths = [p for given in args.episodes for p in episode_paths(given, include_partial=False)]
    if not paths:
        raise ConfigurationError(f"no finished episodes in {', '.join(map(str, args.episodes))}")
    done = export_lerobot(paths, args.out, fps=args.fps)
    print(f"wrote {done.episodes} episodes, {done.frames} frames at {done.fps} fps ({len(done.features)} features)"
          f" as a LeRobot dataset in {done.root}")
    return 0
