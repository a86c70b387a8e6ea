#!/bin/sh
# Fourier-Mellin's peak significance (docs/fourier_mellin.md, "Confidence"): for each clip, the
# smallest rotation-scale and translation significance over its pairs, and how many pairs are
# ok with the default min_significance. The values are read from the refusal messages of a
# run with min_significance=1e9, which name both (`-v` prints them).
#
# Usage (from the repository root, after a Release build): docs/registration/fm_significance.sh [OUT]
# Environment: EGOTRACK (the binary), DATA (../shared/data).
set -e
B=${EGOTRACK:-build/bin/egotrack}
DATA=${DATA:-../shared/data}
OUT=${1:-out/fm-significance}
mkdir -p "$OUT"
clip() {  # name, input
  name=$1; shift
  "$B" -v detect "$@" --boxes "$OUT/$name.txt" --set ego.fourier_mellin.min_significance=1e9 2>&1 |
    sed -n 's/.*rotation-scale \([0-9.]*\), translation \([0-9.]*\) standard.*/\1 \2/p' > "$OUT/$name.sig"
  "$B" -q detect "$@" --boxes "$OUT/$name.txt" --ego "$OUT/$name.csv" > /dev/null
  ok=$(awk -F, 'NR > 1 && $3 == 1' "$OUT/$name.csv" | wc -l)
  pairs=$(awk -F, 'NR > 1' "$OUT/$name.csv" | wc -l)
  awk -v n="$name" -v ok="$ok" -v pairs="$pairs" 'NR == 1 || $1 < rs { rs = $1 } NR == 1 || $2 < t { t = $2 }
    $1 > rsmax { rsmax = $1 } $2 > tmax { tmax = $2 }
    END { printf "| %s | %d | %.1f | %.1f | %.1f | %.1f | %d |\n", n, pairs, rs, rsmax, t, tmax, ok }' "$OUT/$name.sig"
}
echo "| input | pairs | min rotation-scale | max rotation-scale | min translation | max translation | ok |"
echo "|---|---|---|---|---|---|---|"
for c in car-shadow dance-twirl drift-straight scooter-black; do
  [ -d "$DATA/davis/$c" ] && clip "davis-$c" "$DATA/davis/$c/JPEGImages"
done
for s in 02 04 05 09 10 11 13; do
  [ -d "$DATA/mot17-mini/MOT17-$s-FRCNN" ] && clip "mot17-$s" "$DATA/mot17-mini/MOT17-$s-FRCNN/img1"
done
for size in 160x120 320x240 640x480; do
  for cam in jump pan; do
    d="$OUT/seq/$cam-$size"
    [ -f "$d/gt.txt" ] || "$B" -q synth "$d" --camera $cam --size $size --frames 20 --seed 1 --objects 3 > /dev/null
    clip "synth-$cam-$size" "$d"
  done
done
# Pure noise: 20 frames of independent uniform noise per size.
for size in 64x48 160x120 320x240 640x480; do
  d="$OUT/noise-$size"
  if [ ! -d "$d" ]; then
    mkdir -p "$d"
    python3 -c "
import random, struct, sys, zlib
w, h = map(int, sys.argv[2].split('x'))
rng = random.Random(18)
def chunk(t, d): return struct.pack('>I', len(d)) + t + d + struct.pack('>I', zlib.crc32(t + d) & 0xffffffff)
for i in range(1, 21):
    raw = b''.join(b'\\x00' + rng.randbytes(w) for _ in range(h))
    open(f'{sys.argv[1]}/{i:06d}.png', 'wb').write(b'\\x89PNG\\r\\n\\x1a\\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, 8, 0, 0, 0, 0))
        + chunk(b'IDAT', zlib.compress(raw)) + chunk(b'IEND', b''))
" "$d" "$size"
  fi
  clip "noise-$size" "$d"
done
