#!/usr/bin/env bash
# docs/scaling.md's check: a generated MOTChallenge-style root run unsharded, as 2 shards by GNU
# parallel and as a 3-task Slurm job array; every output file but the summaries must be equal.
#   SLURM_CONF=/tmp/slurm/slurm.conf docs/scaling/check.sh /tmp/scale   (without SLURM_CONF: no Slurm)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
work=${1:?usage: check.sh WORKDIR}
export EGOTRACK=${EGOTRACK:-$here/../../build/bin/egotrack}
rm -rf "$work" && mkdir -p "$work" && cd "$work"
"$here/make_root.sh" MOT-SYN 6
nice "$EGOTRACK" -q track MOT-SYN --no-video --threads 1 -o all
nice parallel -j 2 "$EGOTRACK" -q track MOT-SYN --no-video --threads 1 --shard {}/2 -o par ::: 0 1
"$EGOTRACK" summary merge par/summary.shard-*.json -o par/summary.json
diff -r -x 'summary*' all par && echo "GNU parallel, 2 shards: identical to the unsharded run"
if [ -n "${SLURM_CONF:-}" ]; then
  sbatch --wait --array=0-2 "$here/slurm_array.sh" MOT-SYN slurm
  "$EGOTRACK" summary merge slurm/summary.shard-*.json -o slurm/summary.json
  diff -r -x 'summary*' all slurm && echo "Slurm job array, 3 shards: identical to the unsharded run"
fi
