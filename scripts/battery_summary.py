"""Summarise the folders of ``scripts/battery.sh`` (or any ``handsdk eval --out`` folders).

    python scripts/battery_summary.py OUT [OUT ...]
    python scripts/battery_summary.py --pool seed3 seed5 seed9   # one evaluation, several seeds
    python scripts/battery_summary.py --paired touch_s0 notouch_s0 OUT   # two controllers, same trials

One block per evaluation: success totals per controller and task, grid 3/3 counts, the sweep,
and the trials where interpolation fails (the issue's goal), totalled with a 95% interval
when several objects have them. ``--cells`` also lists every object's cell. ``--pool`` adds
those trials totalled over every evaluation read, per controller and task: one seed's few
dozen trials move a rate by several points, so judge a candidate on several seeds' pool (a
controller is matched by its label, which names the file it was loaded from). ``--paired A B``
matches the two controllers' grasped trials on the same object, task, seed and offset (from each
folder's ``outcomes.jsonl``, so A and B may come from different evaluations of the same offsets)
and gives, per task, the trials only one of them succeeds in and the sign test on those: the
paired comparison of an ablation (docs/results.md).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from handsdk.evaluation.intervals import interval_text, sign_test_p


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


def _trial_key(outcome: dict[str, Any]) -> tuple[Any, ...]:
    """The key ``handsdk eval --baseline-from`` matches trials by (evaluation.baseline): (protocol,
    object, task, seed, offset to the micrometre); the grid repeats its seeds at every
    position, and the sweep its offsets at every task value. Not imported: that module loads the
    simulation."""
    extra = outcome["extra"]
    return (extra.get("protocol"), extra["object"], outcome["task"], extra["seed"],
            tuple(round(float(x) * 1e6) for x in outcome["offset"]))


def paired(outcomes: list[dict[str, Any]], a: str, b: str) -> list[str]:
    """Lines comparing controllers ``a`` and ``b`` (labels, or the stems they begin with) trial
    by trial, per task, over the grasped trials both ran."""
    def named(label: str, name: str) -> bool:
        return label == name or label.startswith(name + " ")

    runs: dict[tuple[Any, ...], dict[str, bool]] = {}
    for o in outcomes:
        if o.get("grasped", True):
            for name in (a, b):
                if named(o["controller"], name):
                    runs.setdefault(_trial_key(o), {})[name] = bool(o["success"])
    both = {key: r for key, r in runs.items() if len(r) == 2}
    lines = []
    for task in sorted({key[2] for key in both}):
        pairs = [(r[a], r[b]) for key, r in both.items() if key[2] == task]
        only_a = sum(x and not y for x, y in pairs)
        only_b = sum(y and not x for x, y in pairs)
        lines.append(f"  paired task {task:+g}: {a} {sum(x for x, _ in pairs)}, {b} {sum(y for _, y in pairs)} "
                     f"of {len(pairs)}; only {a} {only_a}, only {b} {only_b}, "
                     f"sign test p = {sign_test_p(only_a, only_b):.2g}")
    return lines or [f"  paired: no grasped trial ran under both {a!r} and {b!r}"]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("folders", nargs="+", type=Path)
    p.add_argument("--cells", action="store_true", help="every object's cell too")
    p.add_argument("--pool", action="store_true",
                   help="also total the trials where interpolation fails over every evaluation read")
    p.add_argument("--paired", nargs=2, metavar=("A", "B"),
                   help="also compare two controllers on the trials both ran (labels or stems)")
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
    if args.paired:
        outcomes = [json.loads(line) for f in found for line in (f.parent / "outcomes.jsonl").read_text().splitlines()
                    if line.strip()]
        print(f"== paired over {len(found)} evaluations")
        print("\n".join(paired(outcomes, *args.paired)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
