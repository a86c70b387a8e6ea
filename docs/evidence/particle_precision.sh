#!/bin/sh
# Particle precision (issue 13, item 6) on the five real clips of ../shared/data, at their own
# size and at half size (DAVIS 427x240, bear02 320x180, as measure.sh), default settings: the
# share of the particle filter's weight on the datasets' object masks, beside recall and
# precision at IoU 0.5 of the same run's tracks.
#
# Usage (from the repository root, after a Release build):
#   docs/evidence/particle_precision.sh OUT [egotrack track options...]
#   e.g. docs/evidence/particle_precision.sh out/pp --threads 1
# Prints a Markdown table (also OUT/summary.md). EGOTRACK=path picks the binary.
set -e
B=${EGOTRACK:-build/bin/egotrack}
DATA=${DATA:-../shared/data}
OUT=$1; shift
N=${NICE:-nice}
mkdir -p "$OUT"
{
  echo "| clip | size | particle precision | frames scored | precision | recall | F1 |"
  echo "|---|---|---:|---:|---:|---:|---:|"
  for size in full half; do
    for clip in davis/car-shadow davis/drift-straight davis/scooter-black davis/dance-twirl fbms-bear02; do
      src="$DATA/$clip"
      name=$(basename "$clip")
      masks="$src/Annotations"; [ -d "$masks" ] || masks="$src/GroundTruth"
      resize=""
      if [ "$size" = half ]; then
        resize="--resize 427x240"; [ "$name" = fbms-bear02 ] && resize="--resize 320x180"
      fi
      d="$OUT/$size/$name"
      mkdir -p "$d"
      # shellcheck disable=SC2086
      $N "$B" -q track "$src" $resize --no-video --tracks "$d/tracks.txt" --particles-out "$d/particles.csv" "$@" > /dev/null
      "$B" -q eval --masks "$masks" --particles "$d/particles.csv" --json > "$d/pp.json"
      "$B" -q eval --gt "$src/gt.txt" --tracks "$d/tracks.txt" --json > "$d/eval.json"
      python3 - "$name" "$size" "$d" <<'PY'
import json, sys
name, size, d = sys.argv[1:]
pp = json.load(open(f"{d}/pp.json"))["particle_precision"]
det = json.load(open(f"{d}/eval.json"))["detection"]
print(f"| {name} | {size} | {pp['precision']:.3f} | {pp['frames']} | {det['precision']:.3f} | {det['recall']:.3f} | {det['f1']:.3f} |")
PY
    done
  done
} | tee "$OUT/summary.md"
