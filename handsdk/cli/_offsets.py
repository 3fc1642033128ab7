"""The random initial offsets' square, as ``handsdk collect`` and ``handsdk rollouts`` take it:
``--offset-mm`` (half-width) and ``--centre-mm`` (where it sits, to aim at a corner)."""

from __future__ import annotations

import argparse


def add_offset_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--offset-mm", type=float, default=5.0, help="half-width of the random initial offsets")
    p.add_argument("--centre-mm", type=float, nargs=2, default=(0.0, 0.0), metavar=("X", "Y"),
                   help="centre of the offsets' square (e.g. -3 -3 with --offset-mm 2: the -x, -y"
                        " corner, where a learner fails)")


def offset_square(args: argparse.Namespace) -> tuple[float, tuple[float, float]]:
    """The square's half-width and centre, m, as the collectors take them."""
    return args.offset_mm / 1000, (args.centre_mm[0] / 1000, args.centre_mm[1] / 1000)
