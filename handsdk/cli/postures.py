"""``handsdk postures``: design start and goal postures for an object and write them as JSON
(twist and push, or with ``--translate`` seed 001's translate)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from handsdk.cli._options import add_object_argument


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("postures", help="solve start/twist/push (or translate) postures for an object (JSON)")
    add_object_argument(p)
    p.add_argument("--translate", action="store_true",
                   help="the translate postures (<object>_translate) instead of twist and push")
    p.add_argument("--start-flex-rad", "--start-flex", type=float, default=0.0, metavar="RAD", dest="start_flex",
                   help="flex the start grasp's index j1 and thumb j2 this much past the solved pinch, "
                        "for a firmer grip (0.02 holds the 40 mm sphere at every push-grid position; default 0, "
                        "as shipped)")
    p.add_argument("--grasp-force-n", "--grasp-force", type=float, default=None, metavar="N",
                   dest="grasp_force",
                   help="press each pad to N newtons before the stage lets go: the close flexes index j1"
                        " and thumb j2 on only where the pads do not press yet (0.05 holds the 40 mm sphere"
                        " at 48 of the push grid's 49 positions; default: off, as shipped)")
    p.add_argument("--out", type=Path, default=None, help="file to write (default: stdout)")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from handsdk.interfaces.errors import ConfigurationError
    from handsdk.skills.base import PUSH, TRANSLATE, TWIST
    from handsdk.skills.postures.design import TaskDesign, design, no_goal_note

    try:
        postures = design(args.object.config(),
                          TaskDesign(start_flex=args.start_flex, grasp_force=args.grasp_force),
                          translate=args.translate)
    except (ValueError, RuntimeError, ConfigurationError) as err:  # RuntimeError: the centred trial drops the object
        print(f"handsdk postures: {err}", file=sys.stderr)
        return 2
    missing = sorted(({TRANSLATE} if args.translate else {TWIST, PUSH}) - set(postures.goals))
    if missing:  # a cube does not roll: its push stays, its twist goes
        print(f"handsdk postures: {no_goal_note(missing)}", file=sys.stderr)
    if args.out is None:
        sys.stdout.write(postures.to_json())
    else:
        print(f"wrote {postures.save(args.out)}", file=sys.stderr)
    return 0
