#!/bin/bash
# Best-of-N stage times of the street paths (docs/parallax.md, "Speed"): egotrack track on
# one scene with one thread, summary.json `stages` (mean ms per frame), the minimum over N
# runs of each stage (the least disturbed by other load on the machine).
#   docs/parallax/speed.sh SCENE [N] [PATH...]   PATH: epi-ev epi-ev-klt epi-ev-3f epi-ev-s4 epi-ev-rr stereo 2d (default all)
# SCENE: a street scene of docs/parallax/score.sh (with K.yaml, right/, calib.yaml).
set -euo pipefail
E=${EGOTRACK:-build/bin/egotrack}
D=$1; N=${2:-3}; shift $(( $# < 2 ? $# : 2 )); PATHS=${*:-2d epi-ev epi-ev-klt stereo}
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
K="--estimator epipolar --intrinsics $D/K.yaml"
echo "path ego_motion_ms compensation_ms pipeline_ms fps load [stereo stages ms]"
for M in $PATHS; do
  case $M in
    2d) A="" ;;
    epi-ev) A="$K --evidence epipolar" ;;
    epi-ev-klt) A="$K --evidence epipolar --set ego.epipolar.descriptor=klt" ;;
    epi-ev-3f) A="$K --evidence epipolar --set evidence.epipolar.three_frame=true" ;;
    epi-ev-s4) A="$K --evidence epipolar --set evidence.epipolar.flow_stride=4" ;;
    epi-ev-rr) A="$K --evidence epipolar --set ego.epipolar.refit_ransac=true" ;;
    stereo) A="--right $D/right --stereo-calib $D/calib.yaml" ;;
  esac
  for i in $(seq "$N"); do
    nice -n 5 $E -q track "$D" -o "$T/$M-$i" --no-video --set threads=1 $A > /dev/null
  done
  python3 - "$T" "$M" "$N" <<'PY'
import json, os, sys
t, m, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
st = [json.load(open(f"{t}/{m}-{i}/summary.json"))["stages"] for i in range(1, n + 1)]
best = lambda k: min(s[k]["ms"] for s in st if k in s) if any(k in s for s in st) else float("nan")
p = best("pipeline")
# The stereo path's stages have their own names (stereo_disparity, _flow, _odometry, _residual).
extra = " ".join(f"{k[7:]}={best(k):.1f}" for k in sorted(st[0]) if k.startswith("stereo_"))
print(f"{m} {best('ego_motion'):.1f} {best('compensation'):.1f} {p:.1f} {1000 / p:.1f} {os.getloadavg()[0]:.1f} {extra}".rstrip())
PY
done
