#!/usr/bin/env bash
# The main job on built-in defaults:
#  1. installs what is missing and builds (scripts/setup.sh);
#  2. the runtime alone: writes a small demo model and runs it with omni-run;
#  3. the robot app: makes the demo policy if it is missing (records episodes of the scripted
#     demonstration in the synthetic scene with `omni-robot record`, trains the PyTorch
#     reference policy on them for a few steps, exports it with its spatial-attention output
#     and converts it with omni-convert), then runs `omni-robot run` on the simulated robot
#     for about ten seconds and prints the latency table and where the video is;
#  4. replays the policy over the recorded episodes: the per-joint action error table.
#
#   OMNI_BUILD_DIR=build           where setup.sh builds (binaries in $OMNI_BUILD_DIR/bin)
#   OMNI_SKIP_SETUP=1              use an existing build (no install, no rebuild)
#   OMNI_DEMO_TRAIN_STEPS=30       training steps for the demo policy (CPU time: ~3 s per step)
#   OMNI_DEMO_SECONDS=10           length of the closed-loop run
#   OMNI_DEMO_PRIORITY=10          SCHED_FIFO priority of the loop threads (loop.realtime_priority;
#                                  needs root or CAP_SYS_NICE, else a warning and normal
#                                  scheduling); 0 = normal scheduling, which on a loaded 2-core
#                                  machine shows deadline misses from CPU contention
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
if [ "${OMNI_SKIP_SETUP:-0}" != 1 ]; then
  ./scripts/setup.sh
fi
BUILD_DIR=${OMNI_BUILD_DIR:-build}
BIN="$ROOT/$BUILD_DIR/bin"
OUT="$ROOT/$BUILD_DIR/demo"
PYTHON=/usr/bin/python3  # Debian's, with python3-torch
mkdir -p "$OUT"

echo "== the runtime: omni-run on a small demo model"
"$BIN/omni-demo-model" -o "$OUT/demo.omni"
"$BIN/omni-run" "$OUT/demo.omni" --random-inputs --seed 1 --runs 20 --threads 2 --output-dir "$OUT/outputs"

CONFIG="$ROOT/apps/robot/configs/sim.yaml"
MODEL="$OUT/omniadapt_demo.omni"
if [ ! -f "$MODEL" ]; then
  echo "== the demo policy: record, train, export, convert (once; delete $MODEL to redo)"
  rm -rf "$OUT/episodes"
  # Simulated clock: the recording is the same on every machine and takes a few seconds.
  "$BIN/omni-robot" record --config "$CONFIG" --set loop.clock=simulated --output-dir "$OUT/episodes" --quiet
  # The "tiny" reference configuration at the cameras' 120x160 with a 20-step chunk: small
  # enough for a 30 Hz loop on two CPU cores (apps/robot/configs/sim.yaml says why).
  echo "training ${OMNI_DEMO_TRAIN_STEPS:-30} steps on the recorded episodes (a minute or two on 2 cores)"
  (cd converters/torch &&
    "$PYTHON" -m omniadapt.train --task "pick=$OUT/episodes" --config tiny \
      --cameras cam_high,cam_chest,cam_wrist --image-size 120x160 --chunk-size 20 \
      --steps "${OMNI_DEMO_TRAIN_STEPS:-30}" --batch-size 4 --out "$OUT/omniadapt_demo.pt" | tail -n 1 &&
    "$PYTHON" -m omniadapt.export "$OUT/omniadapt_demo.pt" "$OUT/omniadapt_demo.onnx" --spatial-attention)
  "$BIN/omni-convert" "$OUT/omniadapt_demo.onnx" -o "$MODEL.tmp"
  mv "$MODEL.tmp" "$MODEL"
fi

echo "== the robot: omni-robot run on the simulated robot, ${OMNI_DEMO_SECONDS:-10} s"
"$BIN/omni-robot" run --config "$CONFIG" --set "policy.model=$MODEL" \
  --set "loop.realtime_priority=${OMNI_DEMO_PRIORITY:-10}" \
  --duration "${OMNI_DEMO_SECONDS:-10}" --output-dir "$OUT/robot"

echo "== replay: the policy over the recorded episodes (per-joint action error)"
"$BIN/omni-robot" replay --config "$CONFIG" --set "policy.model=$MODEL" --set "replay.episodes=$OUT/episodes" \
  --set outputs.video=false --output-dir "$OUT/replay"

echo "== done"
echo "latency table above (metrics: $OUT/robot/metrics.json, histogram: $OUT/robot/latency_histogram.png)"
echo "annotated video: $OUT/robot/annotated.avi"
echo "replay error: $OUT/replay/replay.json"
