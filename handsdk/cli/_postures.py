"""``--postures FILE`` for the commands that take an object's postures from
:class:`~handsdk.evaluation.protocols.PostureCache` (``handsdk eval``, ``rollouts``, ``ceiling``):
a file replaces the shipped or designed postures it names, e.g. a firmer start grasp from
``handsdk postures --start-flex 0.02 --out firm.json``."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from handsdk.skills.grasp import GRASP_FORCE


def newtons_or_off(text: str) -> float | None:
    """An argument in N: a finite number > 0, or 0 for off (None)."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"expected newtons >= 0 (0: off), got {text!r}")
    return value or None


def add_postures_argument(p: argparse.ArgumentParser, grasp_force: float | None = GRASP_FORCE) -> None:
    """``--postures`` and :func:`add_grasp_force_argument`."""
    p.add_argument("--postures", type=Path, action="append", default=[], metavar="FILE",
                   help="postures JSON (handsdk postures) used instead of the shipped or designed "
                        "postures it names, e.g. sphere_40 (repeatable)")
    add_grasp_force_argument(p, grasp_force)


def add_grasp_force_argument(p: argparse.ArgumentParser, grasp_force: float | None = GRASP_FORCE) -> None:
    """``--grasp-force N``; ``grasp_force``: the command's default (the evaluations':
    ``GRASP_FORCE``; the commands that record training data: None, the start as solved, as the
    shipped network's data were)."""
    default = "0: the start as solved" if grasp_force is None else f"{grasp_force:g}; 0: the start as solved"
    p.add_argument("--grasp-force", type=newtons_or_off, default=grasp_force, metavar="N",
                   help="the close presses each pad on to N newtons before the stage lets go, where the"
                        " postures set no force of their own (index j1 and thumb j2 flex on only where"
                        f" the pads are lighter; default {default})")
