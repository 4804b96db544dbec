#!/usr/bin/env bash
# Whole-model peer comparison: ours (omni-run) vs ONNX Runtime (onnxruntime-node), PyTorch
# (Debian's) and OpenCV DNN, same ONNX file, same inputs, same thread count. See --help.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
HERE="$ROOT/bench/peers"
ORT_VERSION="1.22.0"   # pinned; its npm package ships the linux-x64 CPU binary

usage() {
  cat <<EOF
usage: bench/peers/compare.sh [options]

Installs what is missing (onnxruntime-node $ORT_VERSION into ORT_DIR, idempotent), builds the
models if missing (bench/peers/make_models.py) and converts them with omni-convert, builds
omni-run/omni-convert/opencv_dnn_bench in the build folder, checks every peer's output against
ONNX Runtime's on the same inputs, then times every model x threads x peer in alternating
rounds and prints one table (median ms, ratios ours/peer) plus memory and correctness tables.

options:
  --runs N          timed runs per peer and round (default 20)
  --rounds K        alternating rounds; a peer's number is the median of its round medians (default 3)
  --threads "1 2"   thread counts (default "1 2")
  --models "..."    from: resnet18 policy_240x320 policy_480x640 (default: all three)
  --peers "..."     from: ours ort torch opencv (default: all)
  --precisions "."  ours at these precisions, from: fp32 bf16 int8 auto (default fp32); below fp32 each
                    model is converted with omni-convert --precision P, its inputs as calibration,
                    and a Precision table gives ours/ORT float32 and the error against PyTorch's
  --torch-runs N    cap on PyTorch's runs for the policy models (default 3; Debian's torch uses
                    the reference BLAS, so one policy run takes seconds)
  --smoke           CI mode: resnet18, 1 thread, 2 runs, 1 round (no timing is judged)
  --no-check        skip the output comparison
  --no-pin          leave every peer to the scheduler (default: taskset to cores 0 ... threads - 1)
  --busy N          keep N busy-looping processes running while timing: how each peer copes with a
                    busy machine (use with --no-pin; default 0)
  --build-dir DIR   CMake build folder with bin/omni-run, bin/omni-convert, bench/opencv_dnn_bench
                    (default build; built there with cmake --build unless --no-build)
  --no-build        do not run cmake --build
  --models-dir DIR  (default BUILD_DIR/peers/models)
  --ort-dir DIR     where node_modules/onnxruntime-node lives (default $ROOT/build/peers)
  --out DIR         where table.md and results.json go (default BUILD_DIR/peers/results)
  -h, --help        this help
EOF
}

RUNS=20 ROUNDS=3 THREADS="1 2" MODELS="resnet18 policy_240x320 policy_480x640" PEERS="ours ort torch opencv" PRECISIONS="fp32"
TORCH_RUNS=3 CHECK=1 PIN=1 BUSY=0 BUILD_DIR="$ROOT/build" DO_BUILD=1 MODELS_DIR="" ORT_DIR="$ROOT/build/peers" OUT=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --runs) RUNS="$2"; shift 2 ;;
    --rounds) ROUNDS="$2"; shift 2 ;;
    --threads) THREADS="$2"; shift 2 ;;
    --models) MODELS="$2"; shift 2 ;;
    --peers) PEERS="$2"; shift 2 ;;
    --precisions) PRECISIONS="$2"; shift 2 ;;
    --torch-runs) TORCH_RUNS="$2"; shift 2 ;;
    --smoke) MODELS="resnet18" THREADS="1" RUNS=2 ROUNDS=1 TORCH_RUNS=1; shift ;;
    --no-check) CHECK=0; shift ;;
    --no-pin) PIN=0; shift ;;
    --busy) BUSY="$2"; shift 2 ;;
    --build-dir) BUILD_DIR="$(realpath -m "$2")"; shift 2 ;;
    --no-build) DO_BUILD=0; shift ;;
    --models-dir) MODELS_DIR="$(realpath -m "$2")"; shift 2 ;;
    --ort-dir) ORT_DIR="$(realpath -m "$2")"; shift 2 ;;
    --out) OUT="$(realpath -m "$2")"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "compare.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
MODELS_DIR="${MODELS_DIR:-$BUILD_DIR/peers/models}"
OUT="${OUT:-$BUILD_DIR/peers/results}"
PY=/usr/bin/python3

# 1. Tools: ours, the converter, the OpenCV DNN peer.
if [[ $DO_BUILD == 1 ]]; then
  [[ -f "$BUILD_DIR/CMakeCache.txt" ]] || { echo "compare.sh: $BUILD_DIR is not a CMake build folder (configure it, or give --build-dir)" >&2; exit 1; }
  targets=(omni-run omni-convert)
  grep -q opencv_dnn_bench "$BUILD_DIR/build.ninja" "$BUILD_DIR/Makefile" 2>/dev/null && targets+=(opencv_dnn_bench)
  cmake --build "$BUILD_DIR" --target "${targets[@]}" -- -j2 >/dev/null
fi
OMNI_RUN="$BUILD_DIR/bin/omni-run" OMNI_CONVERT="$BUILD_DIR/bin/omni-convert"
OPENCV_BENCH="$BUILD_DIR/bench/opencv_dnn_bench"
[[ -x "$OPENCV_BENCH" ]] || OPENCV_BENCH=""
for tool in "$OMNI_RUN" "$OMNI_CONVERT"; do
  [[ -x "$tool" ]] || { echo "compare.sh: $tool missing (build it, or give --build-dir)" >&2; exit 1; }
done

# 2. ONNX Runtime, into the bench-local folder (no install scripts: the CPU binary is in the package).
if [[ " $PEERS " == *" ort "* ]]; then
  installed=""
  pkg="$ORT_DIR/node_modules/onnxruntime-node/package.json"
  [[ -f "$pkg" ]] && installed="$(node -p "require('$pkg').version" 2>/dev/null || true)"
  if [[ "$installed" != "$ORT_VERSION" ]]; then
    echo "compare.sh: installing onnxruntime-node@$ORT_VERSION into $ORT_DIR"
    mkdir -p "$ORT_DIR"
    npm install --prefix "$ORT_DIR" --ignore-scripts --no-audit --no-fund --loglevel=error \
      "onnxruntime-node@$ORT_VERSION" >/dev/null
  fi
  [[ -f "$ORT_DIR/node_modules/onnxruntime-node/bin/napi-v6/linux/x64/onnxruntime_binding.node" || \
     "$(uname -m)" != x86_64 ]] || { echo "compare.sh: onnxruntime-node has no linux-x64 binary" >&2; exit 1; }
fi

# 3. Models (ONNX + torch weights + inputs), then ours (.omni) when missing or stale.
"$PY" "$HERE/make_models.py" "$MODELS_DIR" "$(echo $MODELS | tr ' ' ',')"
for m in $MODELS; do
  onnx="$MODELS_DIR/$m.onnx" omni="$MODELS_DIR/$m.omni"
  if [[ ! -f "$omni" || "$omni" -ot "$onnx" || "$omni" -ot "$OMNI_CONVERT" ]]; then
    "$OMNI_CONVERT" "$onnx" -o "$omni" >/dev/null
  fi
  for p in $PRECISIONS; do
    [[ $p == fp32 ]] && continue
    lowered="$MODELS_DIR/$m.$p.omni"
    if [[ ! -f "$lowered" || "$lowered" -ot "$onnx" || "$lowered" -ot "$OMNI_CONVERT" ]]; then
      # The model's own inputs calibrate (the manifest's .npy files).
      mapfile -t calibrate < <("$PY" -c 'import json, os, sys
m = json.load(open(sys.argv[1]))
for k, v in m["inputs"].items():
    print("--calibrate"); print(k + "=" + os.path.join(os.path.dirname(sys.argv[1]), v))' "$MODELS_DIR/$m.json")
      echo "compare.sh: converting $m at --precision $p"
      "$OMNI_CONVERT" "$onnx" -o "$lowered" --precision "$p" "${calibrate[@]}" 2>/dev/null | sed 's/^/  /'
    fi
  done
done

# 4. Check, time, tabulate.
args=(--models-dir "$MODELS_DIR" --models "$MODELS" --threads "$THREADS" --peers "$PEERS" --precisions "$PRECISIONS" --runs "$RUNS"
      --rounds "$ROUNDS" --torch-runs "$TORCH_RUNS" --omni-run "$OMNI_RUN" --ort-dir "$ORT_DIR" --out "$OUT")
[[ -n "$OPENCV_BENCH" ]] && args+=(--opencv-bench "$OPENCV_BENCH")
[[ $CHECK == 0 ]] && args+=(--no-check)
[[ $PIN == 0 ]] && args+=(--no-pin)
[[ $BUSY != 0 ]] && args+=(--busy "$BUSY")
exec "$PY" "$HERE/compare.py" "${args[@]}"
