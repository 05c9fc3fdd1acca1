#!/usr/bin/env bash
# Regenerates the figures the README's Results section and experiments/README.md quote, at the
# checked-out commit, into out/figures/COMMIT/ (one log per step, the machine's load before each).
# Run it alone on the machine: every timing below is a median or a ratio side by side in one run,
# and still only as quiet as the machine. About 35 minutes on 2 cores with PoCL (the tests step reuses the test build).
#
#   ./scripts/figures.sh            every step
#   ./scripts/figures.sh bench tests   only the named steps (bench tests partition clustering
#                                      partitioners convergence stability model)
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/setup.sh
commit=$(git rev-parse --short=12 HEAD)
if [ -n "$(git status --porcelain --untracked-files=no)" ]; then commit="$commit-dirty"; fi
out=out/figures/$commit
mkdir -p "$out"
steps=${*:-bench tests partitioners partition clustering model convergence stability}
cargo build --release
bin=./target/release/ppmlab
step() {
  local name=$1
  shift
  echo "[figures] $name: $* ($(uptime))" | tee -a "$out/steps.log"
  local t0=$SECONDS
  "$@" > "$out/$name.log" 2>&1 || echo "[figures] $name FAILED (exit $?)" | tee -a "$out/steps.log"
  echo "[figures] $name took $((SECONDS - t0)) s" | tee -a "$out/steps.log"
}
for s in $steps; do
  case $s in
  bench) step bench "$bin" bench-gather --rule-cost --out "$out/bench" ;;
  tests)
    # The accuracy figures (PPM against the path tracer, furnace) and the self-checks' measured
    # margins (exactness, differential, oracle, lit side), printed by the tests themselves.
    step tests cargo test --test convergence --test opencl_exactness \
      --test opencl_differential --test cpu_oracle --test ppm_lit_side -- --nocapture \
      --test-threads=1 ;;
  partition)
    for size in 320x280 1920x1080; do
      for p in object kmeans balanced-kmeans morton hilbert bisection evolutionary \
        evolutionary-climber; do
        step "partition-$p-$size" "$bin" partition --partitioner "$p" --width "${size%x*}" \
          --height "${size#*x}" --grid-divisions 64 --budget-s 30 --out "$out/partition/$p-$size"
      done
    done ;;
  clustering)
    # clustering/README.md's tables: every partitioner on the synthetic Cornell cloud.
    for size in "1920 1080" "320 280"; do
      step "clustering-stats-${size/ /x}" cargo run --release -p ppmlab-clustering --example stats \
        -- $size 30
    done ;;
  partitioners | convergence | stability)
    step "$s" "$bin" experiment "experiments/$s.toml" --out "$out/$s" ;;
  model)
    # The GPU execution model's figures (experiments/README.md, docs/gpu-model.md).
    step model-pocl "$bin" gpu-model --scene cornell --pocl-check --width 160 --height 140 \
      --repeats 5 --chart-dir "$out/model"
    step model-paper "$bin" gpu-model --paper-check
    step model-evolution "$bin" gpu-model --scene cornell --evolution-check \
      --profile gt750m-ddr3,h100 --gather grid --generations 4 --populations 2x4,4x8
    step model-count "$bin" gpu-model --scene cornell --width 1920 --height 1080 \
      --gather grid,grid-thread --json ;;
  *) echo "unknown step $s" >&2; exit 2 ;;
  esac
done
echo "[figures] wrote $out" | tee -a "$out/steps.log"
