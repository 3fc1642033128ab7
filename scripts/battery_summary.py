"""Summarise the folders of ``scripts/battery.sh`` (or any ``handsdk eval --out`` folders).

    python scripts/battery_summary.py OUT [OUT ...]
    python scripts/battery_summary.py --pool seed3 seed5 seed9   # one evaluation, several seeds

One block per evaluation: success totals per controller and task, grid 3/3 counts, the sweep,
and the trials where interpolation fails (the issue's goal), totalled with a 95% interval
when several objects have them. ``--cells`` also lists every object's cell. ``--pool`` adds
those trials totalled over every evaluation read, per controller and task: one seed's few
dozen trials move a rate by several points, so judge a candidate on several seeds' pool (a
controller is matched by its label, which names the file it was loaded from).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from handsdk.evaluation.intervals import interval_text


def summarise(results: dict[str, Any], cells: bool = False) -> list[str]:
    """Lines describing one ``results.json``."""
    totals: dict[tuple[str, str], list[int]] = {}
    lines = []
    for row in results["success"]:
        got = totals.setdefault((row["controller"], row["task_name"]), [0, 0])
        got[0] += row["successes"]
        got[1] += row["trials"]
        if cells:
            lines.append(f"  cell  {row['controller']} {row['task_name']} {row['object']}: "
                         f"{row['successes']}/{row['trials']}")
    head = [f"  {controller} {task}: {s}/{n}" for (controller, task), (s, n) in totals.items()]
    for g in results["grid"]:
        lines.append(f"  grid  {g['controller']} {g['task_name']} {g['object']}: "
                     f"{g['all_succeeded']} of {g['positions']} positions 3/3")
    sweeps: dict[str, list[str]] = {}
    for row in results["sweep"]:
        sweeps.setdefault(row["controller"], []).append(f"{row['task']:+g}: {row['successes']}/{row['trials']}")
    lines += [f"  sweep {controller}: {', '.join(v)}" for controller, v in sweeps.items()]
    hard = results["where_interpolation_fails"]
    lines += [f"  where interpolation fails ({h['protocol']}) {h['controller']} {h['task_name']} "
              f"{h['object']}: {h['successes']}/{h['trials']}" for h in hard]
    # over several objects (the untrained ones), the goal's measure is their total
    lines += [f"  where interpolation fails ({protocol}) {controller} {task}, all {n} objects: {interval_text(s, t)}"
              for (protocol, controller, task), (s, t, n) in hard_totals(hard).items() if n > 1]
    return head + lines


def hard_totals(rows: list[dict[str, Any]]) -> dict[tuple[str, str, str], list[int]]:
    """Rows where interpolation fails, totalled per (protocol, controller, task): successes,
    trials and the number of rows."""
    totals: dict[tuple[str, str, str], list[int]] = {}
    for h in rows:
        got = totals.setdefault((h["protocol"], h["controller"], h["task_name"]), [0, 0, 0])
        got[0] += h["successes"]
        got[1] += h["trials"]
        got[2] += 1
    return totals


def pooled(evaluations: list[dict[str, Any]]) -> list[str]:
    """Lines totalling the trials where interpolation fails over several ``results.json``."""
    totals = hard_totals([h for results in evaluations for h in results["where_interpolation_fails"]])
    return [f"  where interpolation fails ({protocol}) {controller} {task}: {interval_text(s, t)}"
            for (protocol, controller, task), (s, t, _) in totals.items()]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("folders", nargs="+", type=Path)
    p.add_argument("--cells", action="store_true", help="every object's cell too")
    p.add_argument("--pool", action="store_true",
                   help="also total the trials where interpolation fails over every evaluation read")
    args = p.parse_args(argv)
    found = sorted(f for folder in args.folders for f in [*folder.glob("results.json"), *folder.glob("*/results.json")])
    if not found:
        p.error("no results.json under " + ", ".join(map(str, args.folders)))
    evaluations = [json.loads(f.read_text()) for f in found]
    for f, results in zip(found, evaluations):
        print(f"== {f.parent}")
        print("\n".join(summarise(results, cells=args.cells)))
    if args.pool:
        print(f"== pooled over {len(found)} evaluations")
        print("\n".join(pooled(evaluations)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
