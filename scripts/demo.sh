#!/usr/bin/env bash
# The main job on built-in defaults:
#  1. installs what is missing and builds (scripts/setup.sh);
#  2. the runtime alone: writes a small demo model and runs it with omni-run;
#  3. the robot app: makes the demo policy if it is missing: records 50 demonstrations of
#     the closed-loop scripted expert picking the apple in randomized synthetic scenes
#     (`omni-robot record`, simulated clock), trains the PyTorch reference policy on them,
#     exports it with its spatial-attention output and converts it with omni-convert;
#  4. runs `omni-robot run` on the simulated robot for about ten seconds and prints the
#     latency table and where the video is;
#  5. replays the policy over the held-out episode: the per-joint action error table;
#  6. `omni-robot eval`: 20 closed-loop trials on held-out scenes (seeds 1000...), the
#     target / pick / success table.
#
#   OMNI_BUILD_DIR=build           where setup.sh builds (binaries in $OMNI_BUILD_DIR/bin)
#   OMNI_SKIP_SETUP=1              use an existing build (no install, no rebuild)
#   OMNI_DEMO_EPISODES=50          demonstrations to record (the paper's count for apples)
#   OMNI_DEMO_TRAIN_STEPS=3000     training steps for the demo policy (batch 16; ~7-10 steps/s
#                                  on 2 cores: 5-7 minutes)
#   OMNI_DEMO_TRAIN_BUDGET=420     ... or stop training after this many seconds, if sooner
#   OMNI_DEMO_SECONDS=10           length of the closed-loop run
#   OMNI_DEMO_TRIALS=20            closed-loop eval trials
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
  # Simulated clock: the recording is the same on every machine and takes about half a minute.
  "$BIN/omni-robot" record --config "$CONFIG" --set loop.clock=simulated \
    --set "record.episodes=${OMNI_DEMO_EPISODES:-50}" --output-dir "$OUT/episodes" --quiet
  # The "tiny" reference configuration at the cameras' 120x160 with a 20-step chunk: small
  # enough for a 30 Hz loop on two CPU cores (apps/robot/configs/sim.yaml says why).
  # converters/torch/README.md says why these settings close the loop.
  (cd converters/torch &&
    "$PYTHON" -m omniadapt.train --task "pick=$OUT/episodes" --config tiny \
      --cameras cam_high,cam_chest,cam_wrist --image-size 120x160 --chunk-size 20 \
      --steps "${OMNI_DEMO_TRAIN_STEPS:-3000}" --time-budget "${OMNI_DEMO_TRAIN_BUDGET:-420}" \
      --batch-size 16 --lr 1e-3 --out "$OUT/omniadapt_demo.pt" &&
    "$PYTHON" -m omniadapt.export "$OUT/omniadapt_demo.pt" "$OUT/omniadapt_demo.onnx" --spatial-attention)
  "$BIN/omni-convert" "$OUT/omniadapt_demo.onnx" -o "$MODEL.tmp"
  mv "$MODEL.tmp" "$MODEL"
fi

echo "== the robot: omni-robot run on the simulated robot, ${OMNI_DEMO_SECONDS:-10} s"
"$BIN/omni-robot" run --config "$CONFIG" --set "policy.model=$MODEL" \
  --set "loop.realtime_priority=${OMNI_DEMO_PRIORITY:-10}" \
  --duration "${OMNI_DEMO_SECONDS:-10}" --output-dir "$OUT/robot"

echo "== replay: the policy over the held-out episode (per-joint action error)"
HELD_OUT=$(ls "$OUT"/episodes/episode_*.hdf5 | sort -V | tail -n 1)  # the trainer holds out the last one
"$BIN/omni-robot" replay --config "$CONFIG" --set "policy.model=$MODEL" --set "replay.episodes=$HELD_OUT" \
  --set outputs.video=false --output-dir "$OUT/replay"

echo "== eval: ${OMNI_DEMO_TRIALS:-20} closed-loop trials on held-out scenes (simulated clock)"
"$BIN/omni-robot" eval --config "$CONFIG" --set "policy.model=$MODEL" --trials "${OMNI_DEMO_TRIALS:-20}" \
  --output-dir "$OUT/eval"

echo "== done"
echo "latency table above (metrics: $OUT/robot/metrics.json, histogram: $OUT/robot/latency_histogram.png)"
echo "annotated video: $OUT/robot/annotated.avi"
echo "replay error: $OUT/replay/replay.json"
echo "eval: $OUT/eval/eval.json, end frames $OUT/eval/trials.png, video of the first trials $OUT/eval/annotated.avi"
