#!/bin/bash
# Submits a ppmlab sweep as a Slurm job array of N shards and a merge job that runs once every
# shard succeeded:
#
#   experiments/slurm/submit.sh SPEC OUT N [sbatch options...] [-- ppmlab experiment flags...]
#
# e.g. experiments/slurm/submit.sh experiments/partitioners.toml out/experiments/partitioners 8 \
#      --partition=gpu -- --run-timeout 900
set -euo pipefail
usage="usage: $0 SPEC OUT N [sbatch options...] [-- ppmlab experiment flags...]"
spec=${1:?$usage}
out=${2:?$usage}
n=${3:?$usage}
shift 3
case $n in '' | *[!0-9]* | 0) echo "error: N = '$n': expected a positive number of shards" >&2; exit 2 ;; esac
sbatch_opts=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do sbatch_opts+=("$1"); shift; done
[ $# -gt 0 ] && shift
here=$(cd "$(dirname "$0")" && pwd)
jid=$(sbatch --parsable --array=0-$((n - 1)) ${sbatch_opts[@]+"${sbatch_opts[@]}"} \
    "$here/sweep-array.sbatch" "$spec" "$out" "$@")
jid=${jid%%;*}
mid=$(sbatch --parsable --dependency=afterok:"$jid" ${sbatch_opts[@]+"${sbatch_opts[@]}"} \
    "$here/merge.sbatch" "$out" "$n")
echo "submitted the array $jid ($n shards into $out/shard-*) and the merge $mid into $out"
