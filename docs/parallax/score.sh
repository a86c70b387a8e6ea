#!/bin/bash
# Reproduces the tables of docs/parallax.md: street scenes (egotrack synth --scene 3d --layout
# street --stereo: facades 5 m to each side, parked vehicles, walkers 5-30 px wide at 320x240
# walking along and across the street), tracked by
#   2d        the default (two-pass affine + compensated difference),
#   epi       --estimator epipolar --intrinsics K.yaml (the old difference evidence),
#   epi-ev    the same with --evidence epipolar (epipolar residual flow),
#   epi-imu   epi-ev with the true IMU log, epi-noisy with a noisy one (noisy_imu.py),
#   epi-long  epi-ev with the longer temporal baseline (evidence.epipolar.baseline_frames =
#             $BASELINE_FRAMES, default 4; written to epi-long-$BASELINE_FRAMES),
#   stereo    the stereo residual-flow path (right camera, 0.3 m baseline),
#   stereo-wide  the same with 128 disparities (depths down to 0.6 m at 320x240),
# and scored by egotrack eval (F1 at IoU 0.5 over the frames with ground truth).
#   docs/parallax/score.sh OUT [FRAMES] [SIZES] [SEEDS] [PATHS]
# e.g. docs/parallax/score.sh out/parallax 30 "320x240 640x480" "1 2 3 4 5 6"
# TRACK_ARGS are added to every track run (e.g. "--set threads=1").
# Prints one line per scene: path size seed F1(2d epi epi-ev epi-imu epi-noisy stereo) and
# the evidence the automatic choice picked (summary.json).
set -euo pipefail
E=${EGOTRACK:-build/bin/egotrack}
HERE=$(dirname "$0")
OUT=$1; FRAMES=${2:-30}; SIZES=${3:-320x240}; SEEDS=${4:-1 2 3 4 5 6}; PATHS=${5:-forward turning lateral}
METHODS=${METHODS:-2d epi epi-ev epi-imu epi-noisy stereo}
BASELINE_FRAMES=${BASELINE_FRAMES:-4}; TRACK_ARGS=${TRACK_ARGS:-}
# A scene whose walkers are all ignore regions (hidden, at the border) has nothing to score:
# n/a, left out of the means by table.py.
f1() { if ! awk -F, '$7 == 1 {found = 1} END {exit !found}' "$1/gt.txt"; then echo n/a; return; fi
  $E eval --gt "$1/gt.txt" --tracks "$2/tracks.txt" --json |
  python3 -c "import json,sys;print('%.3f'%json.load(sys.stdin)['detection']['f1'])"; }
echo "path size seed $METHODS"
for P in $PATHS; do
  for Z in $SIZES; do
    for S in $SEEDS; do
      D=$OUT/$P-$Z-$S
      [ -f "$D/scene/gt.txt" ] || nice $E -q synth "$D/scene" --scene 3d --layout street --path $P --size $Z \
        --seed $S --frames $FRAMES --speed 0.1 --yaw-amplitude 8 --yaw-rate 1 --objects 4 --stereo --baseline 0.3
      [ -f "$D/scene/imu_noisy.csv" ] || python3 "$HERE/noisy_imu.py" "$D/scene/imu.csv" "$D/scene/imu_noisy.csv" 0.1 0.02 0.005 $S
      line="$P $Z $S"
      for M in $METHODS; do
        K="--estimator epipolar --intrinsics $D/scene/K.yaml"
        case $M in
          2d) A="" ;;
          epi) A="$K --evidence difference" ;;
          epi-ev) A="$K --evidence epipolar" ;;
          epi-imu) A="$K --evidence epipolar --imu $D/scene/imu.csv" ;;
          epi-noisy) A="$K --evidence epipolar --imu $D/scene/imu_noisy.csv" ;;
          epi-long) A="$K --evidence epipolar --set evidence.epipolar.baseline_frames=$BASELINE_FRAMES" ;;
          stereo) A="--right $D/scene/right --stereo-calib $D/scene/calib.yaml" ;;
          stereo-wide) A="--right $D/scene/right --stereo-calib $D/scene/calib.yaml --set stereo.num_disparities=128" ;;
        esac
        R=$D/$M; [ $M = epi-long ] && R=$D/$M-$BASELINE_FRAMES
        [ -f "$R/tracks.txt" ] || nice $E -q track "$D/scene" -o "$R" --no-video $A $TRACK_ARGS
        line="$line $(f1 "$D/scene" "$R")"
      done
      echo "$line"
    done
  done
done
