#!/usr/bin/env bash
# Quick start, command 1: installs what is missing, then renders the built-in Cornell box with
# default settings into out/render/ (render.png, render.exr, stats.json). Extra arguments are
# passed to `ppmlab render`.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/setup.sh
cargo run --release --quiet -- render "$@"
