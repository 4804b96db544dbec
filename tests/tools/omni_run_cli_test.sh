#!/usr/bin/env bash
# omni-run and omni-demo-model as a user meets them: help, a real run (text and --json), bad
# files, bad flags.
# usage: omni_run_cli_test.sh OMNI_RUN OMNI_DEMO_MODEL
set -u
RUN=$1
DEMO=$2
. "$(dirname "$0")/cli_expect.sh"

expect 0 "usage: omni-run" -- "$RUN" --help
expect 0 "usage: omni-demo-model" -- "$DEMO" --help
expect 2 "no model file given" -- "$RUN"
expect 2 "unknown option '--bogus'" -- "$RUN" x.omni --bogus
expect 2 "--threads takes an integer" -- "$RUN" x.omni --threads zero
expect 2 "no output file" -- "$DEMO"

expect 0 "wrote $T/demo.omni" -- "$DEMO" -o "$T/demo.omni" --size 32
expect 0 "latency over 5 runs: median" -- "$RUN" "$T/demo.omni" --random-inputs --runs 5 --output-dir "$T/out1"
[ -f "$T/out1/probabilities.npy" ] || fail "no probabilities.npy written"
grep -q "'shape': (1, 10)" "$T/out1/probabilities.npy" || fail "probabilities.npy does not have shape (1, 10)"
expect 0 "arena: [0-9]+ bytes" -- "$RUN" "$T/demo.omni" --random-inputs --runs 1 --threads 2 --output-dir "$T/out2"
cmp -s "$T/out1/probabilities.npy" "$T/out2/probabilities.npy" || fail "1 and 2 threads gave different outputs"
expect 0 "profile over 3 runs \(median per step; sum of medians [0-9.]+ ms\)" -- \
  "$RUN" "$T/demo.omni" --random-inputs --runs 3 --profile
expect 0 "%  Conv '" -- "$RUN" "$T/demo.omni" --random-inputs --runs 3 --profile
expect 2 "--isa takes avx512, avx2, neon or reference, got 'sse'" -- "$RUN" "$T/demo.omni" --isa sse
expect 0 "Conv '[^']*' +ref$" -- "$RUN" "$T/demo.omni" --random-inputs --runs 1 --isa reference --steps
expect 2 "--precision takes fp32, bf16 or int8, got 'fp16'" -- "$RUN" "$T/demo.omni" --precision fp16
# The demo's one Gemm is its output head: it stays float32 at bf16 (the policy's bf16 layers: tests/python).
expect 0 "Gemm 'fc' +gemm_f32_packed_" -- "$RUN" "$T/demo.omni" --random-inputs --runs 1 --precision bf16 --steps
expect 0 "\(10 steps, 1 thread, bf16\)" -- "$RUN" "$T/demo.omni" --random-inputs --runs 1 --precision bf16

expect 2 "does not combine with --steps or --profile" -- "$RUN" "$T/demo.omni" --json --profile
"$RUN" "$T/demo.omni" --random-inputs --runs 2 --json --output-dir "$T/out3" > "$T/result.json" || fail "--json run failed"
[ "$(wc -l < "$T/result.json")" -eq 1 ] || fail "--json printed more than one line"
/usr/bin/python3 - "$T/result.json" "$T/out3/probabilities.npy" <<'PY' || fail "--json result lacks keys"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["runs"] == 2 and r["threads"] == 1 and r["steps"] > 0 and r["arena_bytes"] > 0, r
assert set(r["latency_ms"]) == {"median", "min", "p99", "warmup"}, r
assert r["outputs"] == [{"name": "probabilities", "dtype": "float32", "shape": [1, 10], "file": sys.argv[2]}], r
PY

expect 1 "no data for these inputs" -- "$RUN" "$T/demo.omni"
expect 1 "input 'image' is float32\[1, 3, 32, 32\], but .* holds float32\[1, 10\]" -- \
  "$RUN" "$T/demo.omni" --input "image=$T/out1/probabilities.npy"
expect 1 "no input named 'img'" -- "$RUN" "$T/demo.omni" --input "img=$T/out1/probabilities.npy"
expect 1 "cannot open model file" -- "$RUN" "$T/missing.omni"

head -c 300 "$T/demo.omni" > "$T/truncated.omni"
expect 1 "truncated" -- "$RUN" "$T/truncated.omni" --random-inputs
head -c 4096 /dev/urandom > "$T/garbage.omni"
expect 1 "error: " -- "$RUN" "$T/garbage.omni" --random-inputs
size=$(stat -c %s "$T/demo.omni")
cp "$T/demo.omni" "$T/flipped.omni"
printf '\xff' | dd of="$T/flipped.omni" bs=1 seek=$((size - 100)) conv=notrunc status=none
expect 1 "checksum" -- "$RUN" "$T/flipped.omni" --random-inputs

if [ "$failures" -eq 0 ]; then echo "omni-run CLI: all checks passed"; else echo "omni-run CLI: $failures failed"; exit 1; fi
