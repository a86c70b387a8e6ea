#!/bin/bash
# The automatic evidence choice (evidence.kind auto) against the difference, both with the
# epipolar estimator: on planar footage (generated 2-D sequences of docs/tracking.md, the real
# clips in shared/data) it should pick the difference on every frame and so score the same; on
# the street scenes of score.sh it should pick the epipolar evidence.
#   docs/parallax/auto.sh OUT [STREET_SCENES...]     (one thread: --set threads=1)
# AUTO_ARGS="--set evidence.auto_residual=0.2" adds options to the auto runs only.
# Prints: name F1(difference) F1(auto) recall(difference) recall(auto) frames-per-choice.
set -euo pipefail
E=${EGOTRACK:-build/bin/egotrack}
DATA=${DATA:-../shared/data}
OUT=$1; shift
mkdir -p "$OUT"
score() { $E eval --gt "$1" --tracks "$2/tracks.txt" --json |
  python3 -c "import json,sys;d=json.load(sys.stdin)['detection'];print('%.3f %.3f'%(d['f1'],d['recall']))"; }
run() {  # name input gt [extra args]
  local n=$1 in=$2 gt=$3; shift 3
  [ -f "$OUT/$n-diff/tracks.txt" ] || nice $E -q track "$in" -o "$OUT/$n-diff" --no-video --estimator epipolar \
    --evidence difference --set threads=1 "$@" 2>/dev/null
  [ -f "$OUT/$n-auto/tracks.txt" ] || nice $E -q track "$in" -o "$OUT/$n-auto" --no-video --estimator epipolar \
    --evidence auto --set threads=1 ${AUTO_ARGS:-} "$@" 2>/dev/null
  read -r fd rd <<< "$(score "$gt" "$OUT/$n-diff")"
  read -r fa ra <<< "$(score "$gt" "$OUT/$n-auto")"
  echo "$n $fd $fa $rd $ra $(python3 -c "import json;print(json.load(open('$OUT/$n-auto/summary.json'))['evidence_frames'])")"
}
for cam in mixed shake; do
  d="$OUT/syn-$cam"
  [ -f "$d/gt.txt" ] || $E -q synth "$d" --camera $cam --size 320x240 --objects 3 --seed 11 --frames 40
  run "syn-$cam" "$d" "$d/gt.txt"
done
if [ -d "$DATA/davis" ]; then
  for c in car-shadow drift-straight; do run "davis-$c" "$DATA/davis/$c/JPEGImages" "$DATA/davis/$c/gt.txt" --resize 427x240; done
fi
for s in "$@"; do run "street-$(basename "$s")" "$s/scene" "$s/scene/gt.txt" --intrinsics "$s/scene/K.yaml"; done
