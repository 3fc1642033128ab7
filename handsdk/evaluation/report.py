"""Tables and pictures of an evaluation: ``report.md``, ``results.json``, ``outcomes.jsonl`` and
one heat map PNG per grid (OpenCV; seed 002 Fig. 6 marks the 3/3 positions in red). Beside the
papers' tables, :func:`hard_summary` scores each controller where interpolation control fails.

>>> print(markdown_table(["controller", "twist sphere_40"], [["interpolation", "3/10"]]))
| controller | twist sphere_40 |
|---|---|
| interpolation | 3/10 |
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable, Hashable, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import numpy.typing as npt

from handsdk.evaluation.intervals import interval_text, wilson_interval
from handsdk.evaluation.judges import judge_rows, report_section
from handsdk.evaluation.markdown import markdown_table
from handsdk.evaluation.protocols import Results, grid_axis
from handsdk.evaluation.trials import BASELINE, task_label
from handsdk.sim.tasks import Outcome
from handsdk.skills.grip_reflex import GRIP_FLOOR

# Seed 002 Sec. V-A: positions with 3/3 successes, CNN-LSTM (architecture III).
SEED002_GRID_33 = {"twist": 23, "push": 39}


def _finite(value: Any) -> Any:
    """JSON without Infinity/NaN: non-finite floats become null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    return value


def outcome_record(o: Outcome) -> dict[str, Any]:
    return _finite(asdict(o))  # type: ignore[no-any-return]


def success_summary(results: Results) -> list[dict[str, Any]]:
    """One row per controller, task and object of the success protocol."""
    rows = []
    for c in results.controllers:
        for task in results.config.tasks:
            for obj in results.config.objects:
                got = results.select("success", controller=c.label, task=task, object=obj)
                if not got:
                    continue
                rows.append({
                    "controller": c.label, "task": task, "task_name": task_label(task), "object": obj,
                    "trained_object": (obj in c.trained_objects) if c.trained_objects else None,
                    **_tally(got), "reasons": _count(o.reason for o in got),
                })
    return rows


def sweep_summary(results: Results) -> list[dict[str, Any]]:
    rows = []
    for c in results.controllers:
        for task in results.config.sweep:
            got = results.select("sweep", controller=c.label, task=float(task))
            if got:
                rows.append({"controller": c.label, "task": float(task), **_tally(got)})
    return rows


def grid_summary(results: Results) -> list[dict[str, Any]]:
    """Per controller and task: successes at every grid position, (ny, nx), row 0 at -y."""
    cfg = results.config
    if cfg.grid_half_width is None:
        return []
    axis = grid_axis(cfg.grid_half_width, cfg.grid_step)
    index = {round(v * 1e4): i for i, v in enumerate(axis)}  # 0.1 mm keys
    rows = []
    for c in results.controllers:
        for task in cfg.tasks:
            got = results.select("grid", controller=c.label, task=task)
            if not got:
                continue
            counts = np.zeros((len(axis), len(axis)), dtype=int)
            grasped = np.ones_like(counts, dtype=bool)
            for o in got:
                cell = index[round(o.offset[1] * 1e4)], index[round(o.offset[0] * 1e4)]
                counts[cell] += int(o.success)
                grasped[cell] &= o.grasped
            counts[~grasped] = NO_GRASP
            rows.append({
                "controller": c.label, "task": task, "task_name": task_label(task), "object": got[0].extra["object"],
                "axis_mm": [round(v * 1e3, 2) for v in axis], "repeats": cfg.grid_repeats,
                "successes": counts.tolist(), "positions": int(grasped.sum()), "no_grasp": int((~grasped).sum()),
                "all_succeeded": int(np.sum(counts == cfg.grid_repeats)),
            })
    return rows


NO_GRASP = -1  # a grid cell where the start grasp did not hold the object (not counted)

def hard_summary(results: Results) -> list[dict[str, Any]]:
    """The issue's goal where it is stated: success from the offsets within the success protocol's
    square of random offsets from which interpolation control succeeds in fewer than half of its trials.

    Two sources, each needing interpolation among the controllers:

    * ``success``: the random offsets, paired across controllers by their seed. One trial each,
      so "fewer than half" means interpolation failed there.
    * ``grid``: the grid positions inside that square where interpolation succeeded in fewer
      than half of the repeats.

    Offsets where the start grasp does not hold the object count for no one.
    """
    cfg = results.config
    if BASELINE not in {c.label for c in results.controllers}:
        return []

    def by_seed(o: Outcome) -> Hashable:  # the success protocol pairs offsets by trial seed
        return o.extra.get("seed")

    def by_position(o: Outcome) -> Hashable:  # 0.1 mm keys
        return round(o.offset[0] * 1e4), round(o.offset[1] * 1e4)

    def hard_keys(base: Sequence[Outcome], key: Callable[[Outcome], Hashable]) -> set[Hashable]:
        trials: dict[Hashable, list[bool]] = {}
        for o in base:
            if o.grasped:
                trials.setdefault(key(o), []).append(o.success)
        return {k for k, v in trials.items() if 2 * sum(v) < len(v)}

    rows = []
    sources = [("success", obj, by_seed) for obj in cfg.objects]
    if cfg.grid_half_width is not None and cfg.objects:
        sources.append(("grid", cfg.objects[0], by_position))
    for protocol, obj, key in sources:
        for task in cfg.tasks:
            base = [o for o in results.select(protocol, controller=BASELINE, task=task, object=obj)
                    if cfg.in_square(o.offset)]
            if not base:
                continue
            hard = hard_keys(base, key)
            base_hard = [o for o in base if o.grasped and key(o) in hard]
            for c in results.controllers:
                if c.label == BASELINE:
                    continue
                ran = results.select(protocol, controller=c.label, task=task, object=obj)
                if not ran:
                    continue
                got = [o for o in ran if o.grasped and key(o) in hard]
                wins = sum(o.success for o in got)
                rows.append({
                    "protocol": protocol, "controller": c.label, "task": task, "task_name": task_label(task),
                    "object": obj, "offsets": len(hard), "baseline_trials": len(base_hard),
                    "baseline_successes": sum(o.success for o in base_hard),
                    "trials": len(got), "successes": wins, "interval_95": list(wilson_interval(wins, len(got))),
                })
    return rows


def _tally(got: Sequence[Outcome]) -> dict[str, int]:
    """Trials that started from a grasp, their successes and drops, and those with no grasp
    (not counted: no controller ran)."""
    held = [o for o in got if o.grasped]
    return {"trials": len(held), "successes": sum(o.success for o in held),
            "dropped": sum(o.dropped for o in held), "no_grasp": len(got) - len(held)}


def _count(items: Any) -> dict[str, int]:
    out: dict[str, int] = {}
    for item in items:
        out[item] = out.get(item, 0) + 1
    return out


def draw_grid(successes: npt.ArrayLike, axis_mm: Sequence[float], repeats: int, title: str,
              cell: int = 56) -> npt.NDArray[np.uint8]:
    """The heat map of one grid: a cell per position, coloured by successes (red: all of them).

    Args:
        successes: (ny, nx) counts, row 0 at the most negative y; ``NO_GRASP`` where the start
            grasp did not hold the object (drawn grey, "none").
        axis_mm: the grid coordinates, mm (the same for x and y).
        repeats: trials per position.
        title: drawn above the map.

    Returns:
        (H, W, 3) BGR image.
    """
    counts = np.asarray(successes, dtype=int)
    ny, nx = counts.shape
    left, top, bottom, right = 64, 44, 56, 16
    font = cv2.FONT_HERSHEY_SIMPLEX
    (title_width, _), _ = cv2.getTextSize(title, font, 0.5, 1)
    width = max(left + nx * cell + right, left + title_width + right)
    image = np.full((top + ny * cell + bottom, width, 3), 255, np.uint8)
    light, red = np.array([235, 235, 235]), np.array([40, 40, 215])  # BGR
    for r in range(ny):
        for col in range(nx):
            k = int(counts[ny - 1 - r, col])  # +y drawn up
            color = red if k == repeats else light + (np.array([120, 170, 255]) - light) * (max(k, 0) / repeats)
            if k == NO_GRASP:
                color = np.array([160, 160, 160])
            x0, y0 = left + col * cell, top + r * cell
            cv2.rectangle(image, (x0, y0), (x0 + cell - 2, y0 + cell - 2), tuple(int(v) for v in color), -1)
            text = "none" if k == NO_GRASP else f"{k}/{repeats}"
            (w, h), _ = cv2.getTextSize(text, font, 0.45, 1)
            ink = (255, 255, 255) if k == repeats else (40, 40, 40)
            cv2.putText(image, text, (x0 + (cell - w) // 2, y0 + (cell + h) // 2), font, 0.45, ink, 1, cv2.LINE_AA)
    for i, v in enumerate(axis_mm):
        label = f"{v:+.1f}"
        (w, _), _ = cv2.getTextSize(label, font, 0.38, 1)
        cv2.putText(image, label, (left + i * cell + (cell - w) // 2, top + ny * cell + 16), font, 0.38,
                    (0, 0, 0), 1, cv2.LINE_AA)
        cv2.putText(image, label, (8, top + (ny - 1 - i) * cell + cell // 2 + 4), font, 0.38, (0, 0, 0), 1,
                    cv2.LINE_AA)
    cv2.putText(image, "x (mm)", (left + nx * cell // 2 - 24, top + ny * cell + 40), font, 0.45, (0, 0, 0), 1,
                cv2.LINE_AA)
    cv2.putText(image, "y (mm)", (8, top - 8), font, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(image, title, (left, 22), font, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
    return image


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", text).strip("_")


def _grasp_line(grasp_force: float | None) -> str:
    close = ("to the start as solved" if grasp_force is None
             else f"pressing each pad on to {grasp_force:g} N before the stage lets go")
    return (f"The fingers close {close}, unless the postures set a force of their own (`--grasp-force`);"
            f" learned controllers that read the taxels run with a {GRIP_FLOOR:g} N grip reflex unless"
            " their label says otherwise (`--grip-reflex`).")


def render_markdown(results: Results, success: list[dict[str, Any]], grids: list[dict[str, Any]],
                    sweep: list[dict[str, Any]], hard: Sequence[dict[str, Any]] = ()) -> str:
    cfg = results.config
    parts = [
        "# handsdk eval",
        f"Seed {cfg.seed}; offsets uniform in {cfg.square} (stage x-y); objects"
        f" {', '.join(cfg.objects)}.",
        _grasp_line(results.grasp_force),
    ]
    if cfg.encoder_error:
        parts.append(f"The simulated joints' links miss their encoders by up to {cfg.encoder_error:g} rad,"
                     " drawn per joint at each placement (`--encoder-error`).")
    if success:
        columns = list(dict.fromkeys(f"{r['task_name']} {r['object']}" for r in success))
        cells: dict[str, dict[str, str]] = {}
        for r in success:
            mark = "*" if r["trained_object"] is False else ""
            cells.setdefault(r["controller"], {})[f"{r['task_name']} {r['object']}"] = (
                f"{r['successes']}/{r['trials']}{mark}")
        rows = [[label, *(row.get(col, "n/a") for col in columns)] for label, row in cells.items()]
        parts += ["## Success rate (seed 001 Table II, seed 002 Table II)",
                  markdown_table(["controller", *columns], rows)]
        if any(r["trained_object"] is False for r in success):
            parts.append("`*`: an object the controller was not trained on (according to its card).")
        missing = {f"{r['task_name']} {r['object']}": r["no_grasp"] for r in success if r["no_grasp"]}
        if missing:
            parts.append("Counted over the trials that started from a grasp. At some offsets the fingers"
                         " closed on the start posture do not hold the object, so no controller runs;"
                         " those trials are left out (" + ", ".join(f"{k}: {v}" for k, v in missing.items())
                         + " of each controller's).")
    if grids:
        rows = [[g["controller"], g["task_name"], g["object"], f"{g['all_succeeded']}/{g['positions']}",
                 str(SEED002_GRID_33.get(g["task_name"], "-"))] for g in grids]
        parts += [f"## Initial positions with {cfg.grid_repeats}/{cfg.grid_repeats} successes on a"
                  f" {cfg.grid_step * 1e3:.1f} mm grid (seed 002 Fig. 6)",
                  markdown_table(["controller", "task", "object", "all succeeded / positions",
                                  "seed 002 CNN-LSTM"], rows)]
        if any(g["no_grasp"] for g in grids):
            parts.append(f"Positions: those where the start grasp holds the object ({grids[0]['no_grasp']} of"
                         f" {grids[0]['no_grasp'] + grids[0]['positions']} do not; grey in the pictures).")
    if sweep:
        values = sorted({r["task"] for r in sweep})
        by: dict[str, dict[float, str]] = {}
        for r in sweep:
            by.setdefault(r["controller"], {})[r["task"]] = f"{r['successes']}/{r['trials']}"
        parts += ["## Task-parameter sweep (seed 002 Table III)",
                  markdown_table(["controller", *(f"{v:+.1f}" for v in values)],
                                 [[k, *(row.get(v, "n/a") for v in values)] for k, row in by.items()])]
    if hard:
        rows = [[h["controller"], h["task_name"], h["object"], h["protocol"], h["offsets"],
                 f"{h['baseline_successes']}/{h['baseline_trials']}",
                 interval_text(h["successes"], h["trials"]) if h["trials"] else "-"]  # no trials to judge
                for h in hard]
        parts += [f"## Where interpolation control succeeds in fewer than half (offsets within"
                  f" {cfg.square}; the issue's goal: at least 90%)",
                  markdown_table(["controller", "task", "object", "from", "offsets", "interpolation there",
                                  "controller there (95% interval)"], rows),
                  "`success`: the random offsets where interpolation failed its trial; `grid`: the grid"
                  " positions inside that square where it succeeded in fewer than half of the repeats."
                  " The interval is Wilson's, on the controller's success probability there."]
    if results.skipped:
        parts += ["## Skipped", "\n".join(f"- {s}" for s in results.skipped)]
    return "\n\n".join(parts) + "\n"


def write_report(results: Results, out: Path) -> list[Path]:
    """Write ``report.md``, ``results.json``, ``outcomes.jsonl`` and ``grid_*.png`` under ``out``.

    Returns:
        The files written.
    """
    out.mkdir(parents=True, exist_ok=True)
    success, grids, sweep = success_summary(results), grid_summary(results), sweep_summary(results)
    hard = hard_summary(results)
    written = []
    report = out / "report.md"
    judged = judge_rows(results.outcomes)
    report.write_text(render_markdown(results, success, grids, sweep, hard)
                      + report_section(judged, results.config.judge))
    written.append(report)
    data = {
        "config": results.config.model_dump(),
        "grasp_force_n": results.grasp_force,
        "controllers": [{"label": c.label, "reads_task": c.reads_task, "trained_tasks": list(c.trained_tasks),
                         "trained_objects": list(c.trained_objects)} for c in results.controllers],
        "success": success, "grid": grids, "sweep": sweep, "where_interpolation_fails": hard, "judges": judged,
        "skipped": results.skipped,
    }
    summary = out / "results.json"
    summary.write_text(json.dumps(_finite(data), indent=1) + "\n")
    written.append(summary)
    episodes = out / "outcomes.jsonl"
    episodes.write_text("".join(json.dumps(outcome_record(o)) + "\n" for o in results.outcomes))
    written.append(episodes)
    for g in grids:
        title = f"{g['controller']}, {g['task_name']}: {g['all_succeeded']}/{g['positions']} positions all succeeded"
        png = out / f"grid_{_slug(g['controller'])}_{_slug(g['task_name'])}.png"
        cv2.imwrite(str(png), draw_grid(g["successes"], g["axis_mm"], g["repeats"], title))
        written.append(png)
    return written
