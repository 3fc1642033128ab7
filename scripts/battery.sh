#!/usr/bin/env bash
# The held-out battery a twist/push candidate is measured on before it ships (docs/results.md),
# two evaluations at a time on a 2-core machine (25 min measured on 2026-12-17,
# with the untrained objects' interpolation beside them; their second seed, added on 2026-12-18,
# took 10 min on its own, so expect about 30):
#
#   scripts/battery.sh CONTROLLER OUT [extra handsdk eval args, e.g. --soft-start-s 0]
#   python scripts/battery_summary.py OUT
#   python scripts/battery_summary.py --pool OUT/untrained OUT/untrained_seed9   # both seeds' total
#
# CONTROLLER is what `handsdk eval --controller` takes (pretrained, a saved stem, ...).
# JOBS: evaluations at a time (default 2); HANDSDK: the handsdk command (default: the one on PATH);
# BASELINE: an earlier battery's OUT, whose interpolation episodes the evaluations reuse instead of
# running them (handsdk eval --baseline-from: same postures, so give both the same extra args).
# Each evaluation's errors go to OUT/eval.log; the script exits non-zero if any evaluation failed.
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: $0 CONTROLLER OUT [eval args]" >&2; exit 2; }
controller=$1 out=$2; shift 2
export MUJOCO_GL=${MUJOCO_GL:-egl}
handsdk=${HANDSDK:-handsdk}
mkdir -p "$out"
tasks="$handsdk eval --quiet --controller $controller --tasks"  # + the tasks, then the extra args
eval_="$tasks twist push $*"
untrained="cylinder_35 cylinder_45 cylinder_55 sphere_25 sphere_35 sphere_45 sphere_55 egg_35 egg_45 egg_50 egg_55 egg_60"
trained="sphere_40 cylinder_40 cylinder_50 cylinder_60 sphere_60 sphere_30 egg_40 sphere_50"
# One line per evaluation, its folder last; the 40 mm sphere unless --object says otherwise. The
# longest first (the untrained objects, with interpolation beside them: the goal counts the trials
# where it fails; two seeds, as one seed's few dozen such trials can favour a candidate the next
# does not: pool them with battery_summary.py --pool), so the two lanes end together.
cat > "$out/jobs" <<JOBS
$eval_ --trials 20 --seed 3 --object $untrained --out $out/untrained
$eval_ --trials 20 --seed 9 --object $untrained --out $out/untrained_seed9
$eval_ --trials 20 --offset-mm 5 --grid-mm 7.5 --sweep --seed 0 --out $out/seed0_grid_sweep
$tasks twist $* --object sphere_50 --trials 100 --seed 19 --out $out/sphere50_twist
$eval_ --trials 20 --object cylinder_40 --seed 0 --out $out/cylinder40_seed0
$eval_ --trials 20 --object cylinder_40 --seed 1 --out $out/cylinder40_seed1
$eval_ --trials 20 --object cylinder_40 --seed 2 --out $out/cylinder40_seed2
$eval_ --no-baseline --trials 20 --object cylinder_40 --grid-mm 7.5 --seed 0 --out $out/cylinder40_grid
$eval_ --trials 150 --seed 16 --out $out/fresh150
$eval_ --no-baseline --trials 20 --seed 1 --object $trained --out $out/trained_sizes
JOBS
if [ -n "${BASELINE:-}" ]; then  # interpolation's episodes from an earlier battery's folders, not run again
  sed -i "/--no-baseline/! s|--out $out/\(.*\)$|--baseline-from $BASELINE/\1 --out $out/\1|" "$out/jobs"
fi
xargs -P "${JOBS:-2}" -I{} bash -c "{} > /dev/null 2>> '$out/eval.log'" < "$out/jobs"
echo "battery done: python scripts/battery_summary.py $out"
