"""The random initial offsets' square, as the commands take it: ``--centre-mm`` (where it sits,
to aim at a corner) for ``handsdk eval``, ``collect`` and ``rollouts``, and ``--offset-mm``
(half-width) for the last two (``handsdk eval`` names it ``--half-width``)."""

from __future__ import annotations

import argparse


def add_centre_argument(p: argparse.ArgumentParser, half_width_option: str = "--offset-mm") -> None:
    p.add_argument("--centre-mm", type=float, nargs=2, default=(0.0, 0.0), metavar=("X", "Y"),
                   help=f"centre of the offsets' square (e.g. -3.75 -3.75 with {half_width_option} 1.25:"
                        " the -x, -y corner, where a learner fails)")


def centre(args: argparse.Namespace) -> tuple[float, float]:
    """``--centre-mm`` in m."""
    return args.centre_mm[0] / 1000, args.centre_mm[1] / 1000


def add_offset_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--offset-mm", type=float, default=5.0, help="half-width of the random initial offsets")
    add_centre_argument(p)


def offset_square(args: argparse.Namespace) -> tuple[float, tuple[float, float]]:
    """The square's half-width and centre, m, as the collectors take them."""
    return args.offset_mm / 1000, centre(args)
