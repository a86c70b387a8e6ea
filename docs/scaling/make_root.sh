#!/usr/bin/env bash
# A small MOTChallenge-style dataset root of generated sequences, to try sharding on:
#   docs/scaling/make_root.sh ROOT [N]
set -euo pipefail
root=${1:?usage: make_root.sh ROOT [N]}
n=${2:-6}
egotrack=${EGOTRACK:-build/bin/egotrack}
for i in $(seq 1 "$n"); do
  seq=$root/SYN-$(printf %02d "$i")
  "$egotrack" -q synth "$seq/img1" --frames 30 --size 320x240 --seed "$i" --objects 3 --camera pan
  mkdir -p "$seq/gt" && mv "$seq/img1/gt.txt" "$seq/img1/ego_gt.csv" "$seq/gt/"
  printf '[Sequence]\nname=SYN-%02d\nimDir=img1\nframeRate=10\nseqLength=30\nimWidth=320\nimHeight=240\nimExt=.png\n' "$i" > "$seq/seqinfo.ini"
done
echo "$root: $n sequences"
