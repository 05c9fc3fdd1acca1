#!/bin/bash
# One shard of a ppmlab experiment sweep per task of a Slurm job array; merge.sbatch then joins
# the shards. Submit both with submit.sh, or by hand:
#
#   N=8
#   jid=$(sbatch --parsable --array=0-$((N-1)) experiments/slurm/sweep-array.sbatch \
#         experiments/partitioners.toml out/experiments/partitioners)
#   sbatch --dependency=afterok:$jid experiments/slurm/merge.sbatch out/experiments/partitioners $N
#
# Task I of N runs `ppmlab experiment SPEC --shard I/N --out OUT/shard-I --resume` (every N-th
# run of the sweep, starting at I; --resume lets a requeued task keep the runs it finished).
# Arguments after OUT go to `ppmlab experiment` (e.g. --quick, --run-timeout 600).
# PPMLAB names the binary (default: ppmlab on PATH). Adjust the #SBATCH lines to your cluster.
#SBATCH --job-name=ppmlab-sweep
#SBATCH --output=ppmlab-sweep-%A_%a.out
#SBATCH --time=04:00:00
#SBATCH --cpus-per-task=8
#SBATCH --mem=16G
set -euo pipefail
usage="usage: sbatch --array=0-\$((N-1)) $0 SPEC OUT [ppmlab experiment flags...]"
spec=${1:?$usage}
out=${2:?$usage}
shift 2
: "${SLURM_ARRAY_TASK_ID:?not a task of a Slurm job array; $usage}"
first=${SLURM_ARRAY_TASK_MIN:-0}
n=${SLURM_ARRAY_TASK_COUNT:-$((${SLURM_ARRAY_TASK_MAX:?SLURM_ARRAY_TASK_COUNT or _MAX unset} - first + 1))}
i=$((SLURM_ARRAY_TASK_ID - first))
ppmlab=${PPMLAB:-ppmlab}
mkdir -p "$out"
exec "$ppmlab" experiment "$spec" --shard "$i/$n" --out "$out/shard-$i" --resume "$@"
