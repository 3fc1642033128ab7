"""``handsdk relabel``: give recorded DAgger rollouts another expert's labels, in place
(:func:`handsdk.demonstrations.dagger.relabel_rollouts`), e.g. after the demonstrations behind the
expert's correction map improved; the trials and what they visited stay.

    handsdk ceiling --data new_demos --tasks twist --save better_map
    handsdk relabel --expert better_map rollouts/twist
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("relabel", help="label recorded rollouts with another expert (DAgger)")
    p.add_argument("folders", nargs="+", type=Path, help="handsdk rollouts folders or episode files")
    p.add_argument("--expert", required=True, metavar="MAP",
                   help="a correction map's stem (handsdk ceiling --save), or pretrained-map")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from handsdk.data.episode import episode_paths
    from handsdk.demonstrations.dagger import relabel_rollouts
    from handsdk.interfaces.errors import ConfigurationError
    from handsdk.skills.correction_map import load_correction_maps, shipped_map

    try:
        maps, _, _ = load_correction_maps(shipped_map() if args.expert == "pretrained-map" else args.expert)
    except (ConfigurationError, OSError) as err:
        print(f"handsdk relabel: {err}", file=sys.stderr)
        return 2
    missing = [str(f) for f in args.folders if not f.exists()]
    if missing:
        print(f"handsdk relabel: no such folder or file: {', '.join(missing)}", file=sys.stderr)
        return 2
    paths = [p for folder in args.folders for p in episode_paths(folder, include_partial=False)]
    report = relabel_rollouts(paths, maps, name=str(args.expert))
    print(f"relabelled {report.relabelled} rollouts with {args.expert}; skipped {report.skipped}"
          " (not expert-labelled rollouts, or of a task or object the expert has no map for)")
    return 0 if report.relabelled else 1
