#!/usr/bin/env bash
# The 24 generated sequences of docs/tracking.md (mixed and shake cameras, 320x240 with 3 objects
# and 640x480 with 4, seeds 11-16, 60 frames) into DIR/<camera>-<size>-<seed>; a sequence already
# there is kept. Shared by docs/tracking/score.sh, docs/tracking/strides.sh and
# docs/evidence/measure.sh, so that all three score the same sequences.
#   docs/tracking/make_synth.sh DIR        (EGOTRACK=path/to/egotrack to use another binary)
set -e
B=${EGOTRACK:-build/bin/egotrack}
DIR=$1
mkdir -p "$DIR"
for cam in mixed shake; do
  for size in 320x240 640x480; do
    objects=3; [ "$size" = 640x480 ] && objects=4
    for seed in 11 12 13 14 15 16; do
      d="$DIR/$cam-$size-$seed"
      [ -f "$d/gt.txt" ] || "$B" -q synth "$d" --camera "$cam" --size "$size" --objects "$objects" --seed "$seed" --frames 60
    done
  done
done
