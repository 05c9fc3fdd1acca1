#!/usr/bin/env bash
# Quick start, command 2: installs what is missing, then runs the whole test suite
# (unit, integration, differential OpenCL-vs-CPU on PoCL, property and bad-input tests).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/setup.sh
clinfo -l || true
cargo test --workspace "$@"
