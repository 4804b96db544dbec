#!/usr/bin/env bash
# The main job on built-in defaults: builds, writes a small demo model with the model writer
# and runs it with omni-run, printing its outputs, latency and arena size.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
BUILD_DIR=${OMNI_BUILD_DIR:-build}
OUT="$BUILD_DIR/demo"
mkdir -p "$OUT"
"$BUILD_DIR/bin/omni-demo-model" -o "$OUT/demo.omni"
"$BUILD_DIR/bin/omni-run" "$OUT/demo.omni" --random-inputs --seed 1 --runs 20 --threads 2 --output-dir "$OUT/outputs"
