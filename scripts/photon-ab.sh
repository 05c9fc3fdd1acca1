#!/usr/bin/env bash
# Photon pass side by side: alternated renders of two or more ppmlab binaries (e.g. this
# commit's and an older one built in a worktree), 100 000 paths at 64×56 (the eye pass and the
# gather stay small), the fastest photon pass of each render's iterations (stats.json series),
# then per binary the fastest / median / slowest render and the ratio to the first binary paired
# by round. Run it alone on the machine. Needs python3 (to read stats.json).
#
#   scripts/photon-ab.sh old=/tmp/old/ppmlab new=./target/release/ppmlab
#   ROUNDS=10 ITERS=8 SCENE=cornell-caustics BACKEND=opencl scripts/photon-ab.sh ...
set -euo pipefail
rounds=${ROUNDS:-10}
iters=${ITERS:-8}
scene=${SCENE:-cornell}
backend=${BACKEND:-opencl}
if [ $# -lt 2 ]; then
  echo "usage: $0 LABEL=BINARY LABEL=BINARY [...] (ROUNDS, ITERS, SCENE, BACKEND from the environment)" >&2
  exit 2
fi
for spec in "$@"; do
  bin=${spec#*=}
  if [ "$spec" = "$bin" ] || [ ! -x "$bin" ]; then
    echo "$0: '$spec': expected LABEL=BINARY with an executable binary" >&2
    exit 2
  fi
done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
results=$work/results.txt
for r in $(seq 1 "$rounds"); do
  for spec in "$@"; do
    label=${spec%%=*}
    bin=${spec#*=}
    # A fresh directory each time, no newer flags: older binaries run the same command.
    rm -rf "${work:?}/$label"
    "$bin" render --scene "$scene" --width 64 --height 56 --photons 100000 \
      --iterations "$iters" --backend "$backend" --out "$work/$label" \
      > "$work/render.log" 2>&1 || { echo "$label: render failed:" >&2; cat "$work/render.log" >&2; exit 1; }
    python3 - "$work/$label/stats.json" "$r" "$label" >> "$results" <<'PY'
import json, sys
series = json.load(open(sys.argv[1]))["series"]
print(sys.argv[2], sys.argv[3], min(s["photon_ms"] for s in series))
PY
    echo "round $r: $(tail -n 1 "$results")"
  done
done
python3 - "$results" "$scene" "$backend" "$iters" <<'PY'
import collections, statistics as st, sys
ms = collections.defaultdict(dict)
order = []
for line in open(sys.argv[1]):
    r, label, v = line.split()
    if label not in order:
        order.append(label)
    ms[label][int(r)] = float(v)
base = order[0]
print(f"\n{sys.argv[2]}, {sys.argv[3]}, 100000 paths at 64x56, fastest of {sys.argv[4]} iterations per render:")
for label in order:
    v = sorted(ms[label].values())
    ratio = sorted(ms[base][r] / ms[label][r] for r in ms[label])
    print(f"{label:>12}: {v[0]:.1f} / {st.median(v):.1f} / {v[-1]:.1f} ms (fastest / median / slowest); "
          f"{base} / {label} paired by round: median {st.median(ratio):.2f}x "
          f"({ratio[0]:.2f}-{ratio[-1]:.2f}x), fastest over fastest {min(ms[base].values()) / v[0]:.2f}x")
PY
