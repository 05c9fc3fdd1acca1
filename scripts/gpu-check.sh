#!/usr/bin/env bash
# The prepared device check for a task that is lent a GPU machine (the `device` tool's `run`):
# names the OpenCL devices, runs the gather ladder (`ppmlab bench-gather`), the GPU model's
# device check for the GPU it finds (measured against predicted for every rung × partitioner on
# frozen states, `ppmlab gpu-model --device-check`, profile chosen by device name) and the
# paper-tables OpenCL groups on device 0, and writes everything under $OUT (default out/gpu). It needs the
# release binary from this machine: call it with carry = ["target/release/ppmlab"] after
# `cargo build --release`. Nothing here installs packages (the GPU machine has no network).
#
#   ./scripts/gpu-check.sh              full sizes (bench ≈ 1–3 min on a GPU, the packet box's
#                                       bench < 1 min, model ≈ 1–2 min, tables ≈ 5 min)
#   PPMLAB_GPU_QUICK=1 ./scripts/gpu-check.sh   tiny sizes, to try the script itself on PoCL
set -uo pipefail
cd "$(dirname "$0")/.."
out=${OUT:-out/gpu}
bin=${PPMLAB_BIN:-./target/release/ppmlab}
mkdir -p "$out"
log() { echo "[gpu-check] $*" | tee -a "$out/gpu-check.log"; }

if [ ! -x "$bin" ]; then
  log "no $bin: build it (cargo build --release) and carry target/release/ppmlab"
  exit 2
fi
# NVIDIA's driver ships the OpenCL ICD (libnvidia-opencl.so.1) but not always its vendors file.
if [ ! -e /etc/OpenCL/vendors/nvidia.icd ] && ldconfig -p 2>/dev/null | grep -q libnvidia-opencl.so.1; then
  if mkdir -p /etc/OpenCL/vendors 2>/dev/null && echo libnvidia-opencl.so.1 > /etc/OpenCL/vendors/nvidia.icd 2>/dev/null; then
    log "wrote /etc/OpenCL/vendors/nvidia.icd"
  else
    mkdir -p "$out/vendors" && echo libnvidia-opencl.so.1 > "$out/vendors/nvidia.icd"
    export OCL_ICD_VENDORS="$out/vendors"
    log "using OCL_ICD_VENDORS=$OCL_ICD_VENDORS"
  fi
fi
if ! ldconfig -p 2>/dev/null | grep -q 'libOpenCL.so.1'; then
  for d in /usr/local/cuda/lib64 /usr/local/cuda/targets/x86_64-linux/lib /usr/lib/x86_64-linux-gnu; do
    if [ -e "$d/libOpenCL.so.1" ]; then export LD_LIBRARY_PATH="$d${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"; log "libOpenCL.so.1 from $d"; break; fi
  done
fi
command -v nvidia-smi >/dev/null && nvidia-smi -L | tee -a "$out/gpu-check.log"
if ! "$bin" devices > "$out/devices.md" 2> "$out/devices.err"; then
  log "ppmlab devices failed: $(tail -3 "$out/devices.err")"
  exit 1
fi
cat "$out/devices.md"
git rev-parse --short HEAD > "$out/commit.txt" 2>/dev/null || true

rc=0
if [ "${PPMLAB_GPU_QUICK:-0}" = 1 ]; then
  bench=(--sizes 64x56 --photons 5000 --samples 1)
  exp=(--quick)
else
  bench=()
  exp=()
fi
log "bench-gather ${bench[*]}"
timeout 300 "$bin" bench-gather --device 0 "${bench[@]}" --out "$out/bench-gather" > "$out/bench-gather.txt" 2>&1 || { rc=$?; log "bench-gather exit $rc"; }
tail -5 "$out/bench-gather.txt"
# The configuration that meets issue 12's gather targets on PoCL (README "Results"): the packet
# box on bisection-packets beside grid-thread, at 1920x1080 (its quick form at the tiny size).
if [ "${PPMLAB_GPU_QUICK:-0}" = 1 ]; then box=(--sizes 64x56 --photons 5000 --samples 1); else box=(--sizes 1920x1080 --samples 7); fi
log "bench-gather packet box ${box[*]}"
timeout 120 "$bin" bench-gather --device 0 "${box[@]}" --variants grid-thread,grid-packet --no-cpu \
  --partitioner bisection-packets --packet-box --states 0,8 --out "$out/bench-packet-box" \
  > "$out/bench-packet-box.txt" 2>&1 || { rc=$?; log "bench-gather packet box exit $rc"; }
grep -A4 "^| variant" "$out/bench-packet-box.txt" | head -12
# The GPU model for the device found: its profile by device name (profiles/*.toml).
dev=$(sed -n '3p' "$out/devices.md")
case "$dev" in
  *H200*) prof=h200 ;;
  *H100*) prof=h100 ;;
  *"RTX 4090"*) prof=rtx4090 ;;
  *"RTX 3060"*) prof=rtx3060 ;;
  *"GT 750M"*) prof=gt750m-ddr3 ;;
  *"Portable Computing Language"*) prof=pocl ;;
  *) prof= ;;
esac
if [ -z "$prof" ]; then
  log "no shipped profile matches device 0 ($dev): model check skipped"
else
  if [ "${PPMLAB_GPU_QUICK:-0}" = 1 ]; then
    model=("64x56 0,2 1")
    mphot=5000
  else
    model=("320x280 0,2 3" "1920x1080 0 3")
    mphot=100000
  fi
  for m in "${model[@]}"; do
    read -r size states rounds <<< "$m"
    log "gpu-model --device-check --profile $prof at $size (states $states, $rounds round(s))"
    timeout 240 "$bin" gpu-model --scene cornell --device-check --device 0 --profile "$prof" \
      --width "${size%x*}" --height "${size#*x}" --photons "$mphot" --pocl-states "$states" \
      --repeats "$rounds" --chart-dir "$out/model-$size" > "$out/model-$prof-$size.md" 2> "$out/model-$prof-$size.log" \
      || { rc=$?; log "gpu-model --device-check exit $rc (see model-$prof-$size.log)"; }
    tail -1 "$out/model-$prof-$size.md"
  done
fi
log "paper-tables OpenCL groups ${exp[*]}"
timeout 300 "$bin" experiment experiments/paper-tables.toml "${exp[@]}" --groups table1,table2:opencl,table3:opencl-small,table3:opencl-large,table4:opencl-small,table4:opencl-large,beyond \
  --force --out "$out/paper-tables" > "$out/paper-tables.txt" 2>&1 || { rc=$?; log "paper-tables exit $rc (finished runs are in results.csv; rerun with --resume)"; }
tail -3 "$out/paper-tables.txt"
log "done, exit $rc; results under $out"
exit $rc
