#!/bin/sh
# Measures one configuration of the pipeline on everything issue 13 is judged on, and prints
# the tables of docs/tracking.md / docs/evidence.md:
#   - the 24 generated sequences of docs/tracking.md (mixed/shake x 320x240/640x480 x seeds 11-16),
#   - the five real clips of ../shared/data (four DAVIS clips, FBMS bear02) at their own size
#     and at half size (DAVIS 427x240, bear02 320x180),
# each with the particle filter (`--methods two-pass`, the default `egotrack track`) and, with
# DETECT=1, also Thoduka et al.'s threshold detector (`fm-threshold`, the default `egotrack detect`).
#
# Usage (from the repository root, after a Release build):
#   docs/evidence/measure.sh OUT [egotrack report options...]
#   e.g. docs/evidence/measure.sh out/ev/background --set evidence.kind=background
# Extra options go to every `egotrack report` call. Prints Markdown tables (also OUT/summary.md).
# ONLY=real or ONLY=synthetic runs one half; METHODS=hybrid (any `report --methods`) another estimator; EGOTRACK=path picks the binary (default build/bin).
set -e
B=${EGOTRACK:-build/bin/egotrack}
DATA=${DATA:-../shared/data}
OUT=$1; shift
SYN=${SYN:-out/evidence-syn}        # generated once, shared by every configuration measured
METHODS=${METHODS:-two-pass}     # the estimator(s) with the particle filter
[ "${DETECT:-0}" = 1 ] && METHODS=$METHODS,fm-threshold
mkdir -p "$OUT" "$SYN"
"$(dirname "$0")/../tracking/make_synth.sh" "$SYN"
N=${NICE:-nice}
[ "${ONLY:-}" = real ] || $N "$B" -q report "$SYN"/mixed-* "$SYN"/shake-* --methods $METHODS -o "$OUT/synthetic" "$@" > /dev/null
if [ -d "$DATA/davis" ] && [ "${ONLY:-}" != synthetic ]; then
  davis="$DATA/davis/car-shadow $DATA/davis/drift-straight $DATA/davis/scooter-black $DATA/davis/dance-twirl"
  $N "$B" -q report $davis "$DATA/fbms-bear02" --methods $METHODS -o "$OUT/real-full" "$@" > /dev/null
  $N "$B" -q report $davis --methods $METHODS --resize 427x240 -o "$OUT/real-half-davis" "$@" > /dev/null
  $N "$B" -q report "$DATA/fbms-bear02" --methods $METHODS --resize 320x180 -o "$OUT/real-half-fbms" "$@" > /dev/null
fi
python3 "$(dirname "$0")/summarise.py" "$OUT" | tee "$OUT/summary.md"
