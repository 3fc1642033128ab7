#!/usr/bin/env bash
# Every architecture of the two papers on their own protocol, in simulation (docs/results.md):
# 30 successful adaptive demonstrations per task and object, one training run each with
# the same recipe (no DAgger, the quick preset), then success from random offsets beside
# interpolation control. Seed 002 Table II: architectures I-IV, twist and push, 40 mm sphere (II is
# one network per task), with III's ablations without taxels and without touch. Seed 001 Table II:
# architectures I-V, twist and translate, 40 mm sphere and cylinder (one network per motion, trained
# on both objects). About an hour on 2 cores.
#
#   scripts/architectures.sh OUT [TRIALS]        # TRIALS per architecture, task and object (default 20)
#
# HANDSDK: the handsdk command (default: the one on PATH). Steps whose output exists are skipped,
# so a stopped run goes on where it stopped. The tables: OUT/seed002/report.md, OUT/seed001/report.md.
set -euo pipefail
[ $# -ge 1 ] || { echo "usage: $0 OUT [TRIALS]" >&2; exit 2; }
out=$1 trials=${2:-20}
export MUJOCO_GL=${MUJOCO_GL:-egl}
handsdk=${HANDSDK:-handsdk}
mkdir -p "$out"
cd "$out"

# Jobs run two at a time (one torch thread each); a failed job fails the script.
wait_all() { local p; for p in "$@"; do wait "$p"; done; }

collect() {  # OUT ARGS...: the demonstrations, unless already there (a stopped one starts again);
  # on the solved start (--grasp-force-n 0), as the papers' protocol starts
  local dir=$1; shift
  [ -d "$dir" ] && return
  rm -rf "$dir.partial"
  $handsdk collect --quiet --out "$dir.partial" --trials 30 --grasp-force-n 0 "$@" && mv "$dir.partial" "$dir"
}
collect s40 --tasks twist push --seed 38010 & a=$!
{ collect s40t --tasks translate --seed 38011
  collect cyl40 --tasks twist translate --object cylinder_40 --seed 38012; } & b=$!
wait_all $a $b

# Both families train with the quick preset, the joints weighted as the shipped networks were. The
# recurrent networks learn the correction to interpolation at each step; the feed-forward ones the
# goal correction it implies, which keeps a misjudged early step from running away (the
# translate's recipe, docs/skills.md, "Train").
common="--part-weight joints=20 --max-steps 400 --val-fraction 0.25 --seed 0 --threads 1 --quiet"
recurrent="--joint-target correction $common"
feedforward="--joint-target goal_correction $common"
train() {  # STEM ARCH DATA...: handsdk train into nets/<family>/<STEM>, unless already there
  local stem=$1 arch=$2; shift 2
  local dir=nets/${arch%%-*}
  [ -f "$dir/$stem.safetensors" ] && return
  local tmp
  tmp=$(mktemp -d "$dir.tmp.XXXX")
  if ! $handsdk train --arch "$arch" --out "$tmp" "$@" > "$tmp/train.log" 2>&1; then
    mv "$tmp/train.log" "$dir/$stem.failed.log" && rm -rf "$tmp"
    echo "handsdk train $stem failed ($dir/$stem.failed.log):" >&2
    cat "$dir/$stem.failed.log" >&2
    return 1
  fi
  for ext in safetensors json; do mv "$tmp/$arch.$ext" "$dir/$stem.$ext"; done
  mv "$tmp/train.log" "$dir/$stem.log" && rm -rf "$tmp" "$dir/$stem.failed.log"
}
mkdir -p nets/seed002 nets/seed001
jobs=()
# III's two ablations (not in the papers) beside them: without the taxels, and without any touch
for a in I III IV III-no-taxels III-no-touch; do jobs+=("train seed002-$a seed002-$a --data s40 $recurrent"); done
for t in twist push; do jobs+=("train seed002-II-$t seed002-II --data s40 --task $t $recurrent"); done
for a in I II III IV V; do
  jobs+=("train seed001-$a-twist seed001-$a --data s40 cyl40 --task twist $feedforward")
  jobs+=("train seed001-$a-translate seed001-$a --data s40t cyl40 --task translate $feedforward")
done
lane() {  # FIRST: every other job from FIRST on, one after another
  local i
  for ((i = $1; i < ${#jobs[@]}; i += 2)); do ${jobs[i]}; done
}
lane 0 & a=$!
lane 1 & b=$!
wait_all $a $b

# Seed 002's table on the solved start without the grip reflex, as the papers ran; seed 001's
# likewise; judged by the contacts, as results.md's architecture tables were (JUDGE=full for the
# seeds' full judge). A single-task network runs only the task it was trained on.
protocol="--grasp-force-n 0 --grip-reflex-n 0 --judge ${JUDGE:-contacts} --seed 0 --trials $trials --quiet"
evaluate() {  # NAME EVAL-ARGS...: handsdk eval into NAME, unless already there
  local name=$1; shift
  [ -f "$name/results.json" ] || $handsdk eval "$@" $protocol --out "$name" > "$name.log" 2>&1 \
    || { cat "$name.log" >&2; return 1; }
}
evaluate seed002 --controller nets/seed002 --tasks twist push --object sphere_40 & a=$!
evaluate seed001 --controller nets/seed001 --tasks twist translate --object sphere_40 cylinder_40 & b=$!
wait_all $a $b
cat seed002/report.md seed001/report.md
