"""``handsdk dataset info``: what a folder of episodes holds, and a plot of one.

    handsdk dataset info runs/twist                       # episodes, durations, rates, outcomes
    handsdk dataset info runs/twist --plot ep3.png --episode 3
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


def run_info(args: argparse.Namespace) -> int:
    from handsdk.data import Episode, episode_paths
    from handsdk.data.plot import plot_episode

    paths = episode_paths(args.path)
    if not paths:
        print(f"no episodes in {args.path}")
        return 1
    total = 0.0
    for path in paths:
        ep = Episode.open(path)
        total += ep.duration
        rates = ", ".join(f"{p} {s.rate_hz:.0f} Hz" for p, s in ep.streams.items())
        outcome = ep.outcome or "-"
        print(f"{path.name}: {ep.attrs.get('status')}, {len(ep.steps)} steps, {ep.duration:.2f} s, "
              f"task {ep.task or '-'} ({ep.task_parameter:+g}), outcome {outcome}; {rates}")
    print(f"{len(paths)} episodes, {total:.2f} s in all")
    if args.plot is not None:
        chosen = Episode.open(paths[min(args.episode, len(paths) - 1)])
        print(f"plot: {plot_episode(chosen, args.plot)}")
    return 0
