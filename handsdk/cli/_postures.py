"""``--postures FILE`` for the commands that take an object's postures from
:class:`~handsdk.evaluation.protocols.PostureCache` (``handsdk eval``, ``rollouts``, ``ceiling``):
a file replaces the shipped or designed postures it names, e.g. a firmer start grasp from
``handsdk postures --start-flex 0.02 --out firm.json``."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_postures_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument("--postures", type=Path, action="append", default=[], metavar="FILE",
                   help="postures JSON (handsdk postures) used instead of the shipped or designed "
                        "postures it names, e.g. sphere_40 (repeatable)")
    p.add_argument("--grasp-force", type=float, default=None, metavar="N",
                   help="every object's close presses each pad on to N newtons before the stage lets go"
                        " (index j1 and thumb j2 flex on only where the pads are lighter; default: as"
                        " the postures say, for the shipped ones the start as solved)")
