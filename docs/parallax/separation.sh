#!/bin/bash
# The evidence's own quality on street scenes (docs/parallax.md, "Evidence separation"):
# egotrack track --score-evidence scores each frame's motion evidence against the scene's
# object masks; prints ROC AUC, the share of walker pixels above the background's 95th/99th
# percentile and the walkers (ground-truth boxes) more than half of whose pixels are above the
# 99th percentile, per scene and evidence kind.
#   docs/parallax/separation.sh OUT SCENES_ROOT "SEEDS" "PATHS" [KINDS] [-- extra track args]
# SCENES_ROOT holds PATH-320x240-SEED/scene as docs/parallax/score.sh makes them.
# KINDS: difference (the default mono path), epi-diff (--estimator epipolar --intrinsics, the
# difference evidence), epi (the same with --evidence epipolar), epi-imu (with the true IMU).
set -euo pipefail
E=${EGOTRACK:-build/bin/egotrack}
OUT=$1; ROOT=$2; SEEDS=$3; PATHS=$4; KINDS=${5:-difference epi}
shift $(( $# < 5 ? $# : 5 )); [ "${1:-}" = "--" ] && shift
echo "path seed kind auc above_p95 above_p99 walkers_lit"
for P in $PATHS; do
  for S in $SEEDS; do
    D=$ROOT/$P-320x240-$S/scene
    for M in $KINDS; do
      K="--estimator epipolar --intrinsics $D/K.yaml"
      case $M in
        difference) A="" ;;
        epi-diff) A="$K --evidence difference" ;;
        epi) A="$K --evidence epipolar" ;;
        epi-imu) A="$K --evidence epipolar --imu $D/imu.csv" ;;
      esac
      R=$OUT/$P-$S-$M
      rm -rf "$R"
      nice -n 5 $E -q track "$D" -o "$R" --no-video --score-evidence "$D" --set threads=1 $A "$@" > /dev/null
      python3 -c "import json,sys;s=json.load(open('$R/summary.json'))['evidence_separation'];print('$P $S $M %.3f %.3f %.3f %d/%d'%(s['auc'],s['above_p95'],s['above_p99'],s['objects_lit'],s['objects']))"
    done
  done
done
