"""Both judges side by side over an evaluation's outcomes, from the measures every outcome stores
(:mod:`handsdk.sim.tasks.grasp_judge`), and how each controller's failures under the full judge
split into drops, wrong contacts, wrong arrangement and joints on a limit.

Stored outcomes are judged again without running anything, and ``--map`` draws each grid's
positions by the full judge's verdict::

    python -m handsdk.evaluation.judges out/eval/outcomes.jsonl [--map]
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from handsdk.controllers import task_label
from handsdk.evaluation.markdown import markdown_table
from handsdk.interfaces.errors import ConfigurationError
from handsdk.sim.tasks import Outcome
from handsdk.sim.tasks.grasp_judge import FAILURES, Tolerances, failure_of, measures_of

HEAD = ["controller", "task", "protocol", "trials", "contacts judge", "full judge",
        *(f"full: {f}" for f in FAILURES)]


def judge_rows(outcomes: Sequence[Outcome], tolerances: Tolerances | None = None) -> list[dict[str, Any]]:
    """Per controller, task and protocol (in the order met): the trials that started from a
    grasp, successes under each judge, and the full judge's failures by criterion. Outcomes
    recorded before the measures were kept are left out."""
    groups: dict[tuple[str, str, str], list[Outcome]] = {}
    for o in outcomes:
        if o.grasped and measures_of(o) is not None:
            task = o.extra.get("task", o.task)
            key = (o.controller, task_label(task), str(o.extra.get("protocol", "-")))
            groups.setdefault(key, []).append(o)
    rows = []
    for (controller, task, protocol), got in groups.items():
        full = [failure_of(o, "full", tolerances or Tolerances()) for o in got]
        rows.append({
            "controller": controller, "task_name": task, "protocol": protocol, "trials": len(got),
            "contacts": sum(failure_of(o, "contacts", tolerances or Tolerances()) is None for o in got),
            "full": sum(f is None for f in full), "failures": {f: full.count(f) for f in FAILURES}})
    return rows


def render(rows: Sequence[dict[str, Any]]) -> str:
    """The rows as a markdown table."""
    return markdown_table(HEAD, [[r["controller"], r["task_name"], r["protocol"], r["trials"], r["contacts"],
                                  r["full"], *(r["failures"][f] for f in FAILURES)] for r in rows])


def report_section(rows: Sequence[dict[str, Any]], judge: str) -> str:
    """The report's section on the two judges, from :func:`judge_rows` (markdown; empty without rows)."""
    if not rows:
        return ""
    return "\n" + "\n\n".join([
        "## The two judges (issue 39)",
        f"Success above is the {judge} judge's (`--judge`). Contacts: held, each pad's contact within 2.5 mm of"
        " the centred reference trial's. Full: that, and the pinch axis within 15 deg of the reference grasp's,"
        " the pads facing each other no more than 15 deg less, no index or thumb joint within 0.02 rad of a"
        " limit. Failures under the full judge by the first criterion missed:",
        render(rows)]) + "\n"


MAP_LETTERS = {None: "S", "dropped": "D", "contacts": "C", "arrangement": "A", "joint limit": "L", "no grasp": "-"}


def failure_maps(outcomes: Sequence[Outcome]) -> str:
    """Per controller and task of the grid protocol, its positions as letters (rows from +y at
    the top to -y, columns from -x to +x): the full judge's first failed criterion at each
    (S success, D dropped, C contacts, A arrangement, L joint limit, - no grasp; with repeats,
    the most frequent)."""
    grids: dict[tuple[str, str], dict[tuple[float, float], list[str | None]]] = {}
    for o in outcomes:
        if o.extra.get("protocol") == "grid" and (not o.grasped or measures_of(o) is not None):
            key = (o.controller, task_label(o.extra.get("task", o.task)))
            cell = (round(o.offset[0] * 1e3, 1), round(o.offset[1] * 1e3, 1))
            grids.setdefault(key, {}).setdefault(cell, []).append(failure_of(o, "full"))
    parts = []
    for (controller, task), cells in grids.items():
        xs, ys = sorted({x for x, _ in cells}), sorted({y for _, y in cells}, reverse=True)
        lines = [f"{controller}, {task} (x {xs[0]:+g} .. {xs[-1]:+g} mm, y {ys[0]:+g} at the top):"]
        lines += [" ".join(_letter(cells.get((x, y), [])) for x in xs) for y in ys]
        parts.append("\n".join(lines))
    return "\n\n".join(parts)


def _letter(failures: list[str | None]) -> str:
    return MAP_LETTERS[max(set(failures), key=failures.count)] if failures else " "


def read_outcomes(path: Path) -> list[Outcome]:
    """The outcomes of an ``outcomes.jsonl`` (``handsdk eval --out``).

    Raises:
        ConfigurationError: the file does not read as outcomes.
    """
    try:
        return [Outcome.from_record(json.loads(line)) for line in path.read_text().splitlines() if line.strip()]
    except (OSError, ValueError, TypeError, KeyError) as err:
        raise ConfigurationError(f"{path}: not an outcomes.jsonl of handsdk eval ({err})") from err


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m handsdk.evaluation.judges", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("outcomes", type=Path, nargs="+", help="outcomes.jsonl files of handsdk eval --out")
    parser.add_argument("--map", action="store_true", help="also draw each grid by the full judge's verdicts")
    parser.add_argument("--angle-tolerance-deg", type=float, default=None, metavar="DEG",
                        help="judge the pinch axis and the pad opposition with DEG instead of their tolerances")
    args = parser.parse_args(argv)
    angle = args.angle_tolerance_deg
    tolerances = Tolerances() if angle is None else Tolerances(pinch_axis=angle, opposition=angle)
    try:
        outcomes = [o for path in args.outcomes for o in read_outcomes(path)]
        print(render(judge_rows(outcomes, tolerances)))
        if args.map:
            print("\n" + failure_maps(outcomes))
    except ConfigurationError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
