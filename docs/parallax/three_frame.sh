#!/bin/bash
# The three-frame depth test on the street scenes (docs/parallax.md, "Three-frame depth test"):
# egotrack track --estimator epipolar --intrinsics K.yaml --evidence epipolar, with
# evidence.epipolar.three_frame off and on, one thread; prints per scene and setting the track
# F1 at IoU 0.5 (egotrack eval), the evidence's ROC AUC, the share of walker pixels above the
# background's 99th percentile and the walkers lit (evidence_separation, docs/evaluation.md).
#   docs/parallax/three_frame.sh OUT SCENES_ROOT "SEEDS" "PATHS" [-- extra track args]
# SCENES_ROOT holds PATH-320x240-SEED/scene as docs/parallax/score.sh makes them.
set -euo pipefail
E=${EGOTRACK:-build/bin/egotrack}
OUT=$1; ROOT=$2; SEEDS=$3; PATHS=$4
shift 4; [ "${1:-}" = "--" ] && shift
echo "path seed three_frame f1 auc above_p99 walkers_lit"
for P in $PATHS; do
  for S in $SEEDS; do
    D=$ROOT/$P-320x240-$S/scene
    for T in false true; do
      R=$OUT/$P-$S-$T
      rm -rf "$R"
      nice -n 5 $E -q track "$D" -o "$R" --no-video --score-evidence "$D" --set threads=1 --estimator epipolar \
        --intrinsics "$D/K.yaml" --evidence epipolar --set evidence.epipolar.three_frame=$T "$@" > /dev/null
      if awk -F, '$7 == 1 {found = 1} END {exit !found}' "$D/gt.txt"; then
        F=$($E eval --gt "$D/gt.txt" --tracks "$R/tracks.txt" --json | python3 -c "import json,sys;print('%.3f'%json.load(sys.stdin)['detection']['f1'])")
      else
        F=n/a
      fi
      python3 -c "import json;s=json.load(open('$R/summary.json'))['evidence_separation'];print('$P $S $T $F %.3f %.3f %d/%d'%(s['auc'],s['above_p99'],s['objects_lit'],s['objects']))"
    done
  done
done
