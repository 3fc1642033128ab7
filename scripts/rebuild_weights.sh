#!/usr/bin/env bash
# The recipe that makes the shipped learned controllers (handsdk/models/weights/), as one script:
#
#   scripts/rebuild_weights.sh twist_push OUT [ROUNDS]    # seed 002's CNN-LSTM (architecture III)
#   scripts/rebuild_weights.sh translate  OUT [ROUNDS]    # seed 001's network V
#
# twist_push: adaptive demonstrations of both tasks (150 per task within +-5 mm, 80 within
# +-7.5 mm, 60 on the 50 mm sphere), behavioural cloning of correction targets, then ROUNDS
# rounds of DAgger (the network's own trials labelled by the shipped correction map) and a
# blend of the last two rounds outside the tactile encoder (`handsdk average --keep encoder.`).
# translate: demonstrations on the 40 mm sphere and cylinder, a correction map per shape as the
# expert (`handsdk ceiling --save`), cloning, then ROUNDS rounds of DAgger.
#
# The shipped weights came from this recipe with more rounds and objects added along the way;
# their cards' `data.source` name every round's command and seed (`python -c "import json;
# print(json.load(open('handsdk/models/weights/twist_push.json'))['data']['source'])"`). So the
# script rebuilds controllers of the same kind, not the shipped tensors bit for bit. Measure a
# rebuilt controller with `handsdk eval --controller OUT/final ...` (docs/results.md).
#
# Time on 2 CPU cores: collection about 1 h, each training 10-20 min, each DAgger round about
# 30 min. HANDSDK: the handsdk command (default: the one on PATH). Each step writes into its own
# folder and a finished step is skipped when the script is run again (collect into X.partial,
# then move), so a stopped rebuild resumes.
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: $0 twist_push|translate OUT [ROUNDS]" >&2; exit 2; }
kind=$1 out=$2 rounds=${3:-3}
case $kind in twist_push|translate) ;; *) echo "unknown controller $kind: twist_push or translate" >&2; exit 2 ;; esac
export MUJOCO_GL=${MUJOCO_GL:-egl}
handsdk=${HANDSDK:-handsdk}
mkdir -p "$out"
# The shipped weights' demonstrations and rollouts started from the solved start grasp, without
# the contact-guarded close that is today's default (0.05 N).
g="--grasp-force-n 0"

# step FOLDER COMMAND...: run COMMAND with --out FOLDER.partial unless FOLDER exists, then move it.
step() {
  local folder=$1; shift
  if [ -e "$folder" ]; then echo "done already: $folder"; return; fi
  rm -rf "$folder.partial"
  echo "+ $* --out $folder"
  "$@" --out "$folder.partial"
  mv "$folder.partial" "$folder"
}

# Training settings shared by every round: correction targets, the joints' loss weighted up.
case $kind in
  twist_push)
    arch=seed002-III tasks="twist push" target=correction expert=pretrained-map
    step "$out/demos/near" "$handsdk" collect --tasks twist push --trials 150 --seed 10 $g --quiet
    step "$out/demos/wide" "$handsdk" collect --tasks twist push --trials 80 --offset-mm 7.5 --seed 12 $g --quiet
    step "$out/demos/s50" "$handsdk" collect --tasks twist push --trials 60 --object sphere_50 --seed 14 $g --quiet
    ;;
  translate)
    arch=seed001-V tasks=translate target=goal_correction expert=""
    step "$out/demos/s40" "$handsdk" collect --tasks translate --trials 150 --seed 10 $g --quiet
    step "$out/demos/cyl40" "$handsdk" collect --tasks translate --object cylinder_40 --trials 100 --seed 11 $g --quiet
    [ -e "$out/maps/sphere.json" ] || { mkdir -p "$out/maps"; "$handsdk" ceiling --data "$out/demos/s40" \
      --tasks translate --save "$out/maps/sphere"; }
    [ -e "$out/maps/cylinder.json" ] || "$handsdk" ceiling --data "$out/demos/cyl40" --tasks translate \
      --object cylinder_40 --save "$out/maps/cylinder"
    ;;
esac
train=("$handsdk" train --arch "$arch" --joint-target "$target" --part-weight joints=20 --max-steps 400 --quiet)

step "$out/round0" "${train[@]}" --data "$out/demos" --epochs 30 --patience 6
data=("$out/demos")
for r in $(seq 1 "$rounds"); do
  learner="$out/round$((r - 1))/$arch"
  seed=$((100 * r))
  if [ "$kind" = twist_push ]; then
    step "$out/rollouts$r/near" "$handsdk" rollouts --controller "$learner" --expert "$expert" \
      --tasks $tasks --trials 150 --seed "$seed" $g --quiet
    step "$out/rollouts$r/wide" "$handsdk" rollouts --controller "$learner" --expert "$expert" \
      --tasks $tasks --trials 100 --offset-mm 7.5 --mix 0.3 --seed $((seed + 1)) $g --quiet
  else
    step "$out/rollouts$r/s40" "$handsdk" rollouts --controller "$learner" --expert "$out/maps/sphere" \
      --tasks translate --trials 150 --seed "$seed" $g --quiet
    step "$out/rollouts$r/cyl40" "$handsdk" rollouts --controller "$learner" --expert "$out/maps/cylinder" \
      --object cylinder_40 --tasks translate --trials 100 --seed $((seed + 1)) $g --quiet
  fi
  data+=("$out/rollouts$r")
  step "$out/round$r" "${train[@]}" --data "${data[@]}" --init "$learner" --lr 3e-4 --val-fraction 0.25 \
    --epochs 15 --patience 5
done

final="$out/round$rounds/$arch"
if [ "$kind" = twist_push ] && [ "$rounds" -ge 2 ]; then
  # The last two rounds blended outside the tactile encoder, which stays the older round's.
  "$handsdk" average "$out/round$((rounds - 1))/$arch" "$final" --keep encoder. --dtype float16 --out "$out/final"
else
  cp "$final.json" "$out/final.json"; cp "$final.safetensors" "$out/final.safetensors"
fi
echo "rebuilt: $out/final (evaluate: $handsdk eval --controller $out/final --tasks $tasks)"
