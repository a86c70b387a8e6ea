#!/bin/sh
# Reproduces the score tables of docs/tracking.md: the default tracker (two-pass affine +
# particle filter) on generated sequences and, when ../shared/data is present, on the real
# clips. Usage: docs/tracking/score.sh [OUT]   (from the repository root, after a build)
set -e
B=${EGOTRACK:-build/bin/egotrack}
OUT=${1:-out/tracking-scores}
DATA=${DATA:-../shared/data}
mkdir -p "$OUT/syn"
"$(dirname "$0")/make_synth.sh" "$OUT/syn"
"$B" -q report "$OUT"/syn/* --methods two-pass -o "$OUT/report-synthetic"
if [ -d "$DATA/davis" ]; then
  clips="$DATA/davis/car-shadow $DATA/davis/drift-straight $DATA/davis/scooter-black $DATA/davis/dance-twirl"
  "$B" -q report $clips --methods two-pass -o "$OUT/report-davis"
  "$B" -q report $clips --methods two-pass --resize 427x240 -o "$OUT/report-davis-427x240"
  "$B" -q report "$DATA/fbms-bear02" --methods two-pass -o "$OUT/report-fbms"
  "$B" -q report "$DATA/mot17-mini/MOT17-05-FRCNN" --methods two-pass -o "$OUT/report-mot17-05"
  "$B" -q report "$DATA/mot17-mini/MOT17-10-FRCNN" "$DATA/mot17-mini/MOT17-11-FRCNN" "$DATA/mot17-mini/MOT17-13-FRCNN" \
    --methods two-pass --resize 960x540 -o "$OUT/report-mot17-1080p"
fi
echo "tables: $OUT/report-*/report.md"
