#!/bin/bash
# Reproduces the tables of docs/stereo.md: for each camera path and seed, a stereo 3-D scene
# (egotrack synth --scene 3d --stereo), the mono pipeline (default two-pass + difference),
# the stereo residual-flow pipeline and seed 002's own boxes, all scored by egotrack eval;
# and egotrack stereo-eval for the disparity, flow and odometry errors.
#   docs/stereo/compare.sh OUT [FRAMES] [BASELINE] [SEEDS...]
# Prints one line per scene: path seed mono-P mono-R stereo-P stereo-R seed002-P seed002-R
# followed by the stereo-eval JSON summary of each scene in OUT/<path>-<seed>/stereo_eval.json.
set -euo pipefail
E=${EGOTRACK:-build/bin/egotrack}
OUT=$1; FRAMES=${2:-30}; BASELINE=${3:-0.12}; shift 3 || true
SEEDS=${*:-1 2 3}
pr() { python3 -c "import json,sys;d=json.load(sys.stdin)['detection'];print('%.3f %.3f'%(d['precision'],d['recall']))"; }
for P in forward turning lateral; do
  for S in $SEEDS; do
    D=$OUT/$P-$S
    [ -d "$D/scene" ] || $E --quiet synth "$D/scene" --scene 3d --stereo --path $P --seed $S --frames $FRAMES \
      --baseline $BASELINE > /dev/null
    $E --quiet track "$D/scene" -o "$D/mono" --no-video > /dev/null
    $E --quiet track "$D/scene" --right "$D/scene/right" --stereo-calib "$D/scene/calib.yaml" -o "$D/stereo" \
      --no-video > /dev/null
    $E stereo-eval "$D/scene" --json > "$D/stereo_eval.json"
    m=$($E eval --gt "$D/scene/gt.txt" --tracks "$D/mono/tracks.txt" --json | pr)
    s=$($E eval --gt "$D/scene/gt.txt" --tracks "$D/stereo/tracks.txt" --json | pr)
    b=$($E eval --gt "$D/scene/gt.txt" --boxes "$D/stereo/stereo_boxes.txt" --json | pr)
    echo "$P $S $m $s $b"
  done
done
