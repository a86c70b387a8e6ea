#!/bin/sh
# Textured movers over a weakly textured background (issue 15): generated 320x240 sequences
# whose background keeps only a small share of its contrast (`--background-contrast`) while a
# few large, strongly textured objects (`--object-size-max`, `--object-contrast 1`) cover a
# large share of the frame, so most tracked corners lie on the objects; the camera moves as
# in the ordinary tables (`--camera mixed`). Every estimator of METHODS runs the default
# tracker (`egotrack report`); registration_table.py prints the grid error of every pair
# against the exact ego-motion, pooled per estimator.
#
# Usage (from the repository root, after a Release build):
#   docs/registration/weak_background.sh [OUT] [METHODS] [egotrack report options...]
#   defaults: out/weak-bg, two-pass,ransac,three-best,fourier-mellin,hybrid
# Environment: EGOTRACK (the binary), FRAMES (30), SEEDS (1 2 3 4 5 6), CONTRAST (0.2),
# OBJECTS (3), SIZE_MAX (0.35), CAMERA (mixed).
set -e
B=${EGOTRACK:-build/bin/egotrack}
OUT=${1:-out/weak-bg}
METHODS=${2:-two-pass,ransac,three-best,fourier-mellin,hybrid}
[ $# -gt 0 ] && shift
[ $# -gt 0 ] && shift
FRAMES=${FRAMES:-30}
SEEDS=${SEEDS:-1 2 3 4 5 6}
CONTRAST=${CONTRAST:-0.2}
OBJECTS=${OBJECTS:-3}
SIZE_MAX=${SIZE_MAX:-0.35}
CAMERA=${CAMERA:-mixed}
seqs=""
for seed in $SEEDS; do
  d="$OUT/seq/weak-$CAMERA-$seed"
  if [ ! -f "$d/gt.txt" ]; then
    "$B" -q synth "$d" --camera "$CAMERA" --frames "$FRAMES" --seed "$seed" --objects "$OBJECTS" \
      --background-contrast "$CONTRAST" --object-size-max "$SIZE_MAX" --object-contrast 1
  fi
  seqs="$seqs $d"
done
nice -n 5 "$B" -q report $seqs --methods "$METHODS" -o "$OUT/report" "$@" > /dev/null
python3 "$(dirname "$0")/registration_table.py" --egotrack "$B" "$OUT/seq" "$OUT/report"
