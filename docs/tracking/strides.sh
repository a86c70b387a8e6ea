#!/bin/sh
# Tracking at a stride (issue 15): the default tracker on every frame, every 6th and every
# 15th frame of docs/tracking/score.sh's generated sequences (60 frames), of longer generated
# ones (300 frames, mixed and shake 320x240, seeds 21-23), and of the real clips of
# ../shared/data (DAVIS, FBMS bear02), per VARIANT (a name and `egotrack report` options;
# --methods two-pass unless they name the methods).
# FBMS bear02 is annotated every 20th frame from frame 1: at stride 6 the run starts on frame
# 2 and at stride 15 on frame 5, so that 7 annotated frames are processed (from frame 1 only
# frame 1 would be, which has no output).
#
# Usage (from the repository root, after a Release build):
#   docs/tracking/strides.sh OUT NAME "OPTIONS" [NAME "OPTIONS" ...]
# e.g. docs/tracking/strides.sh out/strides base "" backfill "--set tracks.backfill=30"
# then docs/tracking/strides.py OUT NAME... prints the tables.
set -e
B=${EGOTRACK:-build/bin/egotrack}
OUT=$1
shift
DATA=${DATA:-../shared/data}
mkdir -p "$OUT/syn" "$OUT/long"
"$(dirname "$0")/make_synth.sh" "$OUT/syn"
for cam in mixed shake; do
  for seed in 21 22 23; do
    d="$OUT/long/$cam-320x240-$seed"
    [ -f "$d/gt.txt" ] || "$B" -q synth "$d" --camera "$cam" --size 320x240 --objects 3 --seed "$seed" --frames 300
  done
done
while [ $# -ge 2 ]; do
  name=$1 opts=$2
  shift 2
  case "$opts" in *--methods*) ;; *) opts="--methods two-pass $opts";; esac
  for n in 1 6 15; do
    # shellcheck disable=SC2086
    "$B" -q report "$OUT"/syn/* --stride $n $opts -o "$OUT/$name/generated-60/stride-$n"
    # shellcheck disable=SC2086
    "$B" -q report "$OUT"/long/* --stride $n $opts -o "$OUT/$name/generated-300/stride-$n"
    if [ -d "$DATA/davis" ]; then
      for c in car-shadow drift-straight scooter-black dance-twirl; do
        # shellcheck disable=SC2086
        "$B" -q report "$DATA/davis/$c" --stride $n $opts -o "$OUT/$name/davis-$c/stride-$n"
      done
      first=1; [ $n = 6 ] && first=2; [ $n = 15 ] && first=5
      # shellcheck disable=SC2086
      "$B" -q report "$DATA/fbms-bear02" --stride $n --first $first $opts \
        -o "$OUT/$name/fbms-bear02/stride-$n"
    fi
  done
done
