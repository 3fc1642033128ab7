"""scripts/battery.sh (the held-out battery behind a shipped twist/push) and its summary."""

from __future__ import annotations

import importlib.util
import json
import subprocess
from pathlib import Path
from types import ModuleType

import pytest

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


def _summary_module() -> ModuleType:
    spec = importlib.util.spec_from_file_location("battery_summary", SCRIPTS / "battery_summary.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _battery_calls(tmp_path: Path, *args: str, **env: str) -> list[str]:
    """Run battery.sh with a stand-in for handsdk that records each call's arguments; the calls."""
    fake = tmp_path / "handsdk"
    fake.write_text(f"#!/usr/bin/env bash\necho \"$@\" >> {tmp_path / 'calls'}\n")
    fake.chmod(0o755)
    subprocess.run([str(SCRIPTS / "battery.sh"), *args], check=True, capture_output=True,
                   env={"HANDSDK": str(fake), "PATH": "/usr/bin:/bin", **env})
    return (tmp_path / "calls").read_text().splitlines()


def test_battery_runs_every_evaluation_with_the_extra_arguments(tmp_path: Path) -> None:
    out = tmp_path / "battery"
    calls = _battery_calls(tmp_path, "some/stem", str(out), "--soft-start", "0")
    folders = sorted(c.split("--out ")[1] for c in calls)
    assert folders == sorted(str(out / n) for n in (
        "seed0_grid_sweep", "sphere50_twist", "cylinder40_seed0", "cylinder40_seed1", "cylinder40_seed2",
        "cylinder40_grid", "fresh150", "untrained", "untrained_seed9", "trained_sizes"))
    assert all("--controller some/stem" in c and "--soft-start 0" in c for c in calls)
    assert not any("--baseline-from" in c for c in calls)  # interpolation runs unless BASELINE says
    assert sum("--sweep" in c for c in calls) == 1
    untrained = [c for c in calls if "/untrained" in c]
    assert len(untrained) == 2 and {c.split("--seed ")[1].split()[0] for c in untrained} == {"3", "9"}
    assert not any("--no-baseline" in c for c in untrained)  # the goal counts where interpolation fails


def test_battery_reuses_an_earlier_batterys_interpolation_episodes(tmp_path: Path) -> None:
    calls = _battery_calls(tmp_path, "some/stem", str(tmp_path / "battery"), BASELINE="/earlier")
    for call in calls:
        name = call.split("--out ")[1].rsplit("/", 1)[1]
        reused = "--no-baseline" not in call
        assert (f"--baseline-from /earlier/{name} --out" in call) == reused, call
    assert sum("--baseline-from" in c for c in calls) == 8


def test_battery_needs_a_controller_and_a_folder() -> None:
    done = subprocess.run([str(SCRIPTS / "battery.sh"), "pretrained"], capture_output=True, text=True)
    assert done.returncode == 2 and "usage" in done.stderr


RESULTS = {
    "success": [
        {"controller": "interpolation", "task_name": "twist", "object": "sphere_40", "successes": 3, "trials": 6},
        {"controller": "net", "task_name": "twist", "object": "sphere_40", "successes": 6, "trials": 6},
        {"controller": "net", "task_name": "twist", "object": "egg_40", "successes": 4, "trials": 5},
    ],
    "grid": [{"controller": "net", "task_name": "twist", "object": "sphere_40", "all_succeeded": 29, "positions": 38}],
    "sweep": [{"controller": "net", "task": -1.0, "successes": 9, "trials": 9},
              {"controller": "net", "task": 0.5, "successes": 8, "trials": 9}],
    "where_interpolation_fails": [{"protocol": "success", "controller": "net", "task_name": "twist",
                                   "object": "sphere_40", "successes": 3, "trials": 3},
                                  {"protocol": "success", "controller": "net", "task_name": "twist",
                                   "object": "egg_40", "successes": 0, "trials": 1}],
}


def test_summary_totals_objects_and_names_each_table() -> None:
    lines = _summary_module().summarise(RESULTS)
    assert "  net twist: 10/11" in lines and "  interpolation twist: 3/6" in lines
    assert "  grid  net twist sphere_40: 29 of 38 positions 3/3" in lines
    assert "  sweep net: -1: 9/9, +0.5: 8/9" in lines
    assert "  where interpolation fails (success) net twist sphere_40: 3/3" in lines
    assert "  where interpolation fails (success) net twist, all 2 objects: 3/4 (30-96%)" in lines
    assert not any("cell" in line for line in lines)
    assert sum("cell" in line for line in _summary_module().summarise(RESULTS, cells=True)) == 3


def test_summary_reads_folders_and_refuses_empty_ones(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "results.json").write_text(json.dumps(RESULTS))
    main = _summary_module().main
    assert main([str(tmp_path)]) == 0
    assert f"== {tmp_path / 'a'}" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main([str(tmp_path / "a" / "missing")])


def test_pool_totals_where_interpolation_fails_over_evaluations(tmp_path: Path,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    for seed in ("seed3", "seed5"):
        (tmp_path / seed).mkdir()
        (tmp_path / seed / "results.json").write_text(json.dumps(RESULTS))
    assert _summary_module().main([str(tmp_path / "seed3"), str(tmp_path / "seed5"), "--pool"]) == 0
    out = capsys.readouterr().out.splitlines()
    pooled = out[out.index("== pooled over 2 evaluations") + 1:]
    assert pooled == ["  where interpolation fails (success) net twist: 6/8 (40-93%)"]


def _outcome(controller: str, x_mm: float, success: bool, task: float = -1.0, grasped: bool = True) -> dict[str, object]:
    return {"controller": controller, "task": task, "offset": [x_mm / 1000, 0.0, 0.0], "success": success,
            "grasped": grasped, "extra": {"object": "sphere_40", "seed": 7}}


def test_paired_counts_the_trials_only_one_controller_wins(tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    a = [_outcome("touch no grip reflex", x, s) for x, s in [(0, True), (1, True), (2, True), (3, False)]]
    b = [_outcome("notouch", x, s) for x, s in [(0, True), (1, False), (2, False), (3, False)]]
    b.append(_outcome("notouch", 4, True))  # a trial A did not run: left out
    a.append(_outcome("touch_r1", 0, False))  # another stem that begins alike: not A
    a.append(_outcome("touch no grip reflex", 5, True, grasped=False))
    b.append(_outcome("notouch", 5, False, grasped=False))  # not grasped: left out
    lines = _summary_module().paired(a + b, "touch", "notouch")
    assert lines == ["  paired task -1: touch 3, notouch 1 of 4; only touch 2, only notouch 0, sign test p = 0.5"]
    for name, rows in (("a", a), ("b", b)):  # from two evaluations' folders
        (tmp_path / name).mkdir()
        (tmp_path / name / "results.json").write_text(json.dumps(RESULTS))
        (tmp_path / name / "outcomes.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    assert _summary_module().main([str(tmp_path), "--paired", "touch", "notouch"]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == lines[0]
    assert _summary_module().paired(a, "touch", "nobody") == [
        "  paired: no grasped trial ran under both 'touch' and 'nobody'"]
