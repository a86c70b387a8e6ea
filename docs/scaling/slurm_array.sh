#!/usr/bin/env bash
# One Slurm array task: the I-th of N shares of a dataset root.
#   sbatch --array=0-3 docs/scaling/slurm_array.sh ROOT OUT
#SBATCH --job-name=egotrack
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
root=${1:?usage: sbatch --array=0-(N-1) slurm_array.sh ROOT OUT}
out=${2:?}
exec "${EGOTRACK:-build/bin/egotrack}" -q track "$root" --no-video --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" -o "$out"
