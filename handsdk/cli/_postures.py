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
