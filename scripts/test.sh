#!/usr/bin/env bash
# Quick start, command 2: installs what is missing, then runs the whole test suite
# (unit, integration, differential OpenCL-vs-CPU on PoCL, property and bad-input tests), with and
# without the OpenCL cargo feature.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/setup.sh
clinfo -l || true
# Both configurations: with the OpenCL backend (the default) and without it (no libOpenCL).
cargo test --workspace "$@"
echo "test.sh: again without the opencl feature (cargo test --workspace --no-default-features)" >&2
cargo test --workspace --no-default-features "$@"
