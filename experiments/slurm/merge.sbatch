#!/bin/bash
# Joins the N shard directories OUT/shard-0 … OUT/shard-(N-1) written by sweep-array.sbatch into
# OUT (results.csv, results.json, charts, report.md); fails naming any shard without results.
#
#   sbatch --dependency=afterok:JOBID experiments/slurm/merge.sbatch OUT N
#
# PPMLAB names the binary (default: ppmlab on PATH).
#SBATCH --job-name=ppmlab-merge
#SBATCH --output=ppmlab-merge-%j.out
#SBATCH --time=00:30:00
#SBATCH --cpus-per-task=1
set -euo pipefail
usage="usage: $0 OUT N"
out=${1:?$usage}
n=${2:?$usage}
ppmlab=${PPMLAB:-ppmlab}
dirs=()
for ((i = 0; i < n; i++)); do
    d="$out/shard-$i"
    if [ ! -f "$d/results.csv" ]; then
        echo "error: $d/results.csv is missing: shard $i of $n did not run or failed" >&2
        exit 1
    fi
    dirs+=("$d")
done
exec "$ppmlab" experiment merge --out "$out" "${dirs[@]}"
