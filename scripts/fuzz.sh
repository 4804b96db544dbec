#!/usr/bin/env bash
# Fuzzes with libFuzzer: builds the fuzz targets (tests/fuzz/NAME_fuzz.cpp) with clang,
# coverage-instrumented, under AddressSanitizer + UndefinedBehaviorSanitizer (build-fuzz/),
# and runs each for SECONDS from its committed seed corpus (tests/fuzz/corpus/NAME). What a
# run learns stays in build-fuzz/corpus/NAME for the next; a crash, leak, timeout or
# out-of-memory is written to build-fuzz/crashes/NAME/ and fails the run. Once fixed, copy
# the input into tests/fuzz/regressions/NAME/: ctest replays it in every build.
#   scripts/fuzz.sh all 30              # every target, 30 s each (what scripts/test.sh runs)
#   scripts/fuzz.sh onnx_import 600     # one target, ten minutes
#   scripts/fuzz.sh --list
#   OMNI_FUZZ_SKIP="episode_file" scripts/fuzz.sh all 30   # all but the named targets
#   OMNI_FUZZ_SEED=1 scripts/fuzz.sh all 30   # a fixed mutation seed (CI's: the same inputs in
#                                            #   the same order on every run, as far as time goes)
# Ends with a table: executions, coverage (edges), features, corpus size, findings.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
TARGETS=(model_file npy onnx_import config realman_reply inspire_frame linkerhand_can episode_file)
usage() { sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'; }
case "${1:-}" in
  -h|--help|"") usage; [ -n "${1:-}" ]; exit $? ;;
  --list) printf '%s\n' "${TARGETS[@]}"; exit 0 ;;
esac
if [ "$1" = all ]; then
  targets=()
  for t in "${TARGETS[@]}"; do  # OMNI_FUZZ_SKIP: names left out of "all"
    [[ " ${OMNI_FUZZ_SKIP:-} " == *" $t "* ]] || targets+=("$t")
  done
elif printf '%s\n' "${TARGETS[@]}" | grep -qx "$1"; then
  targets=("$1")
else
  echo "fuzz.sh: unknown target '$1' (targets: ${TARGETS[*]})" >&2
  exit 2
fi
SECONDS_EACH=${2:-30}
[[ "$SECONDS_EACH" =~ ^[0-9]+$ ]] || { echo "fuzz.sh: SECONDS must be a whole number, got '$SECONDS_EACH'" >&2; exit 2; }

BUILD=build-fuzz
echo "== fuzz build (clang, libFuzzer, ASan + UBSan) in $BUILD/"
CC=clang CXX=clang++ cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DOMNI_FUZZ=ON \
  -DOMNI_SANITIZE=address,undefined -DOMNI_BUILD_TESTS=OFF -DOMNI_BUILD_BENCH=OFF > /dev/null
cmake --build "$BUILD" -j "$(nproc)" --target "${targets[@]/%/_fuzz}"

export ASAN_OPTIONS=fast_unwind_on_malloc=0 UBSAN_OPTIONS=print_stacktrace=1
export LSAN_OPTIONS="suppressions=$ROOT/tests/sanitizers/lsan.supp"
summary=()
failed=0
seed=()
[ -n "${OMNI_FUZZ_SEED:-}" ] && seed=(-seed="$OMNI_FUZZ_SEED")
for t in "${targets[@]}"; do
  corpus="$BUILD/corpus/$t" crashes="$BUILD/crashes/$t" log="$BUILD/logs/$t.log"
  mkdir -p "$corpus" "$crashes" "$(dirname "$log")"
  touch "$BUILD/logs/.start"  # findings are the files newer than this
  echo "== $t: ${SECONDS_EACH} s"
  # -rss_limit_mb: a hostile input that makes us allocate gigabytes is a finding too.
  # episode_file: HDF5 itself asks malloc for terabytes when a corrupt object header says so
  # (inside H5Fopen, before our code sees the file); there malloc may fail, as it does without
  # ASan, and HDF5 reports the file unreadable. Memory really used still counts (-rss_limit_mb).
  extra=() target_asan="$ASAN_OPTIONS"
  if [ "$t" = episode_file ]; then
    extra=(-malloc_limit_mb=1000000000)
    target_asan="$ASAN_OPTIONS:allocator_may_return_null=1"
  fi
  set +e
  ASAN_OPTIONS="$target_asan" "$BUILD/fuzz/${t}_fuzz" "$corpus" "tests/fuzz/corpus/$t" -max_total_time="$SECONDS_EACH" \
    -timeout=10 -rss_limit_mb=2048 "${extra[@]}" -print_final_stats=1 -artifact_prefix="$crashes/" "${seed[@]}" > "$log" 2>&1
  rc=$?
  set -e
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  done_line=$(grep -E '^#[0-9]+[[:space:]]+(DONE|pulse|NEW|REDUCE)' "$log" | tail -1)
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<< "$done_line")
  ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<< "$done_line")
  found=$(find "$crashes" -type f -newer "$BUILD/logs/.start" | wc -l)
  summary+=("$(printf '%-15s %12s %8s %9s %8s %9s' "$t" "${execs:--}" "${cov:--}" "${ft:--}" "$(ls "$corpus" | wc -l)" "$found")")
  if [ $rc -ne 0 ] || [ "$found" -gt 0 ]; then
    failed=1
    echo "fuzz.sh: $t found a problem (exit $rc); inputs in $crashes/, log $log:" >&2
    grep -E 'ERROR|SUMMARY|runtime error|==[0-9]+==' "$log" | head -20 >&2 || tail -30 "$log" >&2
  fi
done
echo
printf '%-15s %12s %8s %9s %8s %9s\n' target executions edges features corpus findings
printf '%s\n' "${summary[@]}"
exit $failed
