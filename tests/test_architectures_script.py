"""scripts/architectures.sh: every architecture of the two papers collected, trained and evaluated."""

from __future__ import annotations

import subprocess
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "architectures.sh"

# A stand-in for handsdk: records each call, and writes what the real command would leave behind
# (the episodes' folder, the trained stem, the evaluation's results); FAIL_ARCH makes one training fail.
FAKE = """#!/usr/bin/env bash
echo "$@" >> "$CALLS"
cmd=$1; shift
arch= out=
while [ $# -gt 0 ]; do
  case $1 in --arch) arch=$2 ;; --out) out=$2 ;; esac
  shift
done
case $cmd in
  collect) mkdir -p "$out" ;;
  train) [ "$arch" = "${FAIL_ARCH:-}" ] && { echo "boom" >&2; exit 1; }
         touch "$out/$arch.safetensors" "$out/$arch.json" ;;
  eval) mkdir -p "$out" && touch "$out/results.json" && echo "# $out" > "$out/report.md" ;;
esac
"""


def _run(tmp_path: Path, *args: str, **env: str) -> subprocess.CompletedProcess[str]:
    fake = tmp_path / "handsdk"
    fake.write_text(FAKE)
    fake.chmod(0o755)
    return subprocess.run([str(SCRIPT), *args], capture_output=True, text=True,
                          env={"HANDSDK": str(fake), "CALLS": str(tmp_path / "calls"), "PATH": "/usr/bin:/bin", **env})


def _calls(tmp_path: Path) -> list[str]:
    path = tmp_path / "calls"
    return path.read_text().splitlines() if path.exists() else []


def test_every_architecture_is_trained_once_and_each_family_evaluated(tmp_path: Path) -> None:
    out = tmp_path / "arch"
    done = _run(tmp_path, str(out), "12")
    assert done.returncode == 0, done.stderr
    calls = _calls(tmp_path)
    collects = [c for c in calls if c.startswith("collect")]
    assert len(collects) == 3 and all("--trials 30" in c for c in collects)
    stems = sorted(p.stem for p in (out / "nets").glob("*/*.safetensors"))
    seed001 = [f"seed001-{a}-{m}" for a in ("I", "II", "III", "IV", "V") for m in ("twist", "translate")]
    seed002 = ["seed002-I", "seed002-II-push", "seed002-II-twist", "seed002-III", "seed002-IV",
               "seed002-III-no-taxels", "seed002-III-no-touch"]
    assert stems == sorted(seed002 + seed001)
    trains = [c for c in calls if c.startswith("train")]
    assert len(trains) == 17
    assert all(("--joint-target correction" in c) == ("seed002" in c) for c in trains)  # goal correction for seed 001
    assert {c.split("--task ")[1].split()[0] for c in trains if "seed002-II " in c} == {"twist", "push"}
    evals = [c for c in calls if c.startswith("eval")]
    assert len(evals) == 2 and all("--grasp-force-n 0 --grip-reflex-n 0" in c and "--trials 12" in c for c in evals)
    assert "# seed002" in done.stdout and "# seed001" in done.stdout  # both reports printed


def test_a_stopped_run_goes_on_without_redoing_what_is_there(tmp_path: Path) -> None:
    out = tmp_path / "arch"
    failed = _run(tmp_path, str(out), FAIL_ARCH="seed001-III")
    assert failed.returncode != 0 and "boom" in failed.stderr
    assert not any(c.startswith("eval") for c in _calls(tmp_path))  # nothing evaluated after a failure
    assert list((out / "nets").glob("seed001/seed001-III-*.failed.log"))  # the failure's log is kept
    trained = {p.stem for p in (out / "nets").glob("*/*.safetensors")}
    assert "seed001-III-twist" not in trained and len(trained) >= 8  # the other lane went on
    first = len(_calls(tmp_path))
    assert _run(tmp_path, str(out)).returncode == 0
    again = [c for c in _calls(tmp_path)[first:] if not c.startswith("eval")]
    assert not any(c.startswith("collect") for c in again)
    assert len(again) == 17 - len(trained)  # only what the first run left out
    assert len({p.stem for p in (out / "nets").glob("*/*.safetensors")}) == 17
    assert not list((out / "nets").glob("*.tmp.*"))  # no half-written training folder left behind
    assert not list((out / "nets").glob("*/*.failed.log"))


def test_the_script_needs_a_folder() -> None:
    done = subprocess.run([str(SCRIPT)], capture_output=True, text=True)
    assert done.returncode == 2 and "usage" in done.stderr
