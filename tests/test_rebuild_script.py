"""scripts/rebuild_weights.sh: the shipped controllers' recipe (demonstrations, cloning, DAgger
rounds, the final blend) runs its steps in order, each round on the one before, and resumes."""

from __future__ import annotations

import subprocess
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "rebuild_weights.sh"

# A stand-in for handsdk: records each call and leaves what the real command would leave behind;
# FAIL_AT makes the call whose --out contains it fail.
FAKE = """#!/usr/bin/env bash
echo "$@" >> "$CALLS"
cmd=$1; shift
arch= out= save=
while [ $# -gt 0 ]; do
  case $1 in --arch) arch=$2 ;; --out) out=$2 ;; --save) save=$2 ;; esac
  shift
done
case "$out" in *"${FAIL_AT:-@none@}"*) echo "boom" >&2; exit 1 ;; esac
case $cmd in
  collect|rollouts) mkdir -p "$out" ;;
  train) mkdir -p "$out" && touch "$out/$arch.safetensors" "$out/$arch.json" ;;
  ceiling) touch "$save.json" "$save.safetensors" ;;
  average) touch "$out.json" "$out.safetensors" ;;
esac
"""


def _run(tmp_path: Path, *args: str, **env: str) -> subprocess.CompletedProcess[str]:
    fake = tmp_path / "handsdk"
    fake.write_text(FAKE)
    fake.chmod(0o755)
    return subprocess.run([str(SCRIPT), *args], capture_output=True, text=True, check=False,
                          env={"HANDSDK": str(fake), "CALLS": str(tmp_path / "calls"), "PATH": "/usr/bin:/bin", **env})


def _calls(tmp_path: Path) -> list[str]:
    path = tmp_path / "calls"
    return path.read_text().splitlines() if path.exists() else []


def test_twist_push_clones_runs_each_dagger_round_on_the_last_and_blends_two(tmp_path: Path) -> None:
    out = tmp_path / "tp"
    done = _run(tmp_path, "twist_push", str(out), "2")
    assert done.returncode == 0, done.stderr
    calls = _calls(tmp_path)
    assert [c.split()[0] for c in calls] == ["collect"] * 3 + ["train"] + (["rollouts"] * 2 + ["train"]) * 2 + ["average"]
    rollouts = [c for c in calls if c.startswith("rollouts")]
    assert all(f"{out}/round0/seed002-III" in c for c in rollouts[:2])
    assert all(f"{out}/round1/seed002-III" in c for c in rollouts[2:])
    last_train = [c for c in calls if c.startswith("train")][-1]
    assert f"--init {out}/round1/seed002-III" in last_train and f"{out}/rollouts2" in last_train
    assert f"average {out}/round1/seed002-III {out}/round2/seed002-III --keep encoder." in calls[-1]
    assert (out / "final.json").exists()


def test_a_stopped_rebuild_resumes_without_redoing_finished_steps(tmp_path: Path) -> None:
    out = tmp_path / "tp"
    failed = _run(tmp_path, "twist_push", str(out), "2", FAIL_AT="round2")
    assert failed.returncode != 0 and not (out / "round2").exists() and (out / "round1").exists()
    before = len(_calls(tmp_path))
    again = _run(tmp_path, "twist_push", str(out), "2")
    assert again.returncode == 0, again.stderr
    redone = _calls(tmp_path)[before:]
    assert [c.split()[0] for c in redone] == ["train", "average"]  # only the failed round and the blend


def test_translate_makes_a_map_per_shape_and_labels_each_shape_with_its_own(tmp_path: Path) -> None:
    out = tmp_path / "tr"
    done = _run(tmp_path, "translate", str(out), "1")
    assert done.returncode == 0, done.stderr
    calls = _calls(tmp_path)
    assert sum(c.startswith("ceiling") for c in calls) == 2
    rollouts = [c for c in calls if c.startswith("rollouts")]
    assert f"--expert {out}/maps/sphere" in rollouts[0] and f"--expert {out}/maps/cylinder" in rollouts[1]
    assert all("--arch seed001-V" in c and "goal_correction" in c for c in calls if c.startswith("train"))
    assert (out / "final.safetensors").exists()


def test_an_unknown_controller_is_refused() -> None:
    done = subprocess.run([str(SCRIPT), "wave", "/nonexistent/x"], capture_output=True, text=True, check=False)
    assert done.returncode == 2 and "unknown controller" in done.stderr
