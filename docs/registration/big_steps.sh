#!/bin/sh
# Big steps between frames: generated sequences whose camera jumps 20-40 px and turns up to
# 10 degrees every frame (`egotrack synth --camera jump`), over the procedural background and
# over real photos (the first frame of six MOT17 sequences in ../shared/data), at 320x240 and
# 640x480, seeds 1-6; every estimator of METHODS runs the default tracker over them
# (`egotrack report`), and big_steps.py prints per estimator and group the share of frames
# registered under 1 px, the share wrong by more than 1 px while written ok=1, and tracks F1.
#
# Usage (from the repository root, after a Release build):
#   docs/registration/big_steps.sh [OUT] [METHODS]     defaults: out/big-steps, two-pass,ransac,fourier-mellin,hybrid
# Environment: EGOTRACK (the binary), DATA (../shared/data), FRAMES (40), STRIDE (1).
set -e
B=${EGOTRACK:-build/bin/egotrack}
OUT=${1:-out/big-steps}
METHODS=${2:-two-pass,ransac,fourier-mellin,hybrid}
DATA=${DATA:-../shared/data}
FRAMES=${FRAMES:-40}
STRIDE=${STRIDE:-1}
CAMERA=${CAMERA:-jump}
SPEED=${SPEED:-1}
photo() {  # the photo of seed $1
  case $1 in
    1) s=02;; 2) s=04;; 3) s=09;; 4) s=10;; 5) s=11;; *) s=13;;
  esac
  echo "$DATA/mot17-mini/MOT17-$s-FRCNN/img1/000001.jpg"
}
groups=""
for bg in procedural photo; do
  if [ "$bg" = photo ] && [ ! -d "$DATA/mot17-mini" ]; then echo "no $DATA/mot17-mini: photo backgrounds left out"; continue; fi
  for size in 320x240 640x480; do
    objects=3; [ "$size" = 640x480 ] && objects=4
    g="$bg-$size"
    groups="$groups $g"
    for seed in 1 2 3 4 5 6; do
      d="$OUT/seq/$g/$CAMERA-$bg-$size-$seed"
      if [ ! -f "$d/gt.txt" ]; then
        extra=""
        [ "$bg" = photo ] && extra="--background $(photo $seed)"
        "$B" -q synth "$d" --camera "$CAMERA" --camera-speed "$SPEED" --size "$size" --objects "$objects" \
          --seed "$seed" --frames "$FRAMES" $extra
      fi
    done
    "$B" -q report "$OUT"/seq/$g/* --methods "$METHODS" --stride "$STRIDE" -o "$OUT/report-$g"
  done
done
python3 "$(dirname "$0")/big_steps.py" --egotrack "$B" --stride "$STRIDE" "$OUT" $groups
