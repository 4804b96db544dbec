#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite with ctest, then again built
# with AddressSanitizer + UndefinedBehaviorSanitizer, and its threaded tests (ctest label
# "threaded") built with ThreadSanitizer; fuzzes every libFuzzer target for a bounded time
# (scripts/fuzz.sh); then cross-builds the runtime, kernels and their tests for aarch64 and
# runs them under qemu-aarch64.
#   ./scripts/test.sh               # everything
#   ./scripts/test.sh -R Conv       # extra arguments go to both ctest runs
#   OMNI_SKIP_AARCH64=1 ./scripts/test.sh
#   OMNI_SKIP_SANITIZERS=1 ./scripts/test.sh   # no sanitizer builds and runs (ASan + UBSan, TSan)
#   OMNI_FUZZ_SECONDS=30 ./scripts/test.sh     # libFuzzer time per fuzz target (0: no fuzzing)
#   OMNI_SLOW_TESTS=1 ./scripts/test.sh   # also the tests labelled slow (480x640 parity, ~12 min)
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
BUILD_DIR=${OMNI_BUILD_DIR:-build}
echo "== x86-64 tests"
SLOW=(-LE slow)
[ "${OMNI_SLOW_TESTS:-0}" = 1 ] && SLOW=()
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$(nproc)" "${SLOW[@]}" "$@"

if [ "${OMNI_SKIP_SANITIZERS:-0}" != 1 ]; then
  # The sanitizer builds: -O1 with line tables only (-g1) is what the sanitizers need (ASan's
  # recommended level; reports keep file:line) and compiles faster than -O2 -g.
  SANITIZER_FLAGS=(-DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG"
                   "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG")
  echo "== AddressSanitizer + UndefinedBehaviorSanitizer: the suite built and run under them"
  # (Without the allocation-counting tests, whose malloc hooks clash with the sanitizer
  # runtime; the full-size parity run, which the golden parity cases cover at small size; and
  # the Python-driven pipelines, torch.reference_policy (Python only) and the experiments
  # smoke (the binaries it drives run under the sanitizers in cli.omni_robot).)
  cmake -S . -B build-asan -G Ninja "${SANITIZER_FLAGS[@]}" -DOMNI_SANITIZE=address,undefined \
    -DOMNI_BUILD_BENCH=OFF > /dev/null
  cmake --build build-asan -j "$(nproc)"
  # Slow unwinding on malloc: the third-party leaks suppressed in tests/sanitizers/lsan.supp
  # come through libraries built without frame pointers.
  ASAN_OPTIONS=fast_unwind_on_malloc=0 LSAN_OPTIONS="suppressions=$PWD/tests/sanitizers/lsan.supp" \
    UBSAN_OPTIONS=print_stacktrace=1 \
    ctest --test-dir build-asan --output-on-failure -j "$(nproc)" -LE 'slow|python' \
      -E '^parity[.]full_size|^cli[.]experiments_smoke$' "$@"

  echo "== ThreadSanitizer: the threaded tests (loop stages, drivers end to end, kernels and the policy at 2-4 threads)"
  # clang. The kernels' thread pool synchronizes with std::atomic only, which ThreadSanitizer
  # sees; third-party libraries are not instrumented, so their own accesses are ignored
  # (ignore_noninstrumented_modules). No suppressions.
  CC=clang CXX=clang++ cmake -S . -B build-tsan -G Ninja "${SANITIZER_FLAGS[@]}" -DOMNI_SANITIZE=thread \
    -DOMNI_BUILD_BENCH=OFF > /dev/null
  cmake --build build-tsan -j "$(nproc)" --target omni_threaded_tests
  TSAN_OPTIONS="halt_on_error=1 ignore_noninstrumented_modules=1" \
    ctest --test-dir build-tsan --output-on-failure -j "$(nproc)" -L threaded "$@"
fi

if [ "${OMNI_FUZZ_SECONDS:-30}" != 0 ]; then
  echo "== libFuzzer: every fuzz target for ${OMNI_FUZZ_SECONDS:-30} s (scripts/fuzz.sh)"
  OMNI_FUZZ_SEED=${OMNI_FUZZ_SEED:-1} ./scripts/fuzz.sh all "${OMNI_FUZZ_SECONDS:-30}"
fi

if [ "${OMNI_SKIP_AARCH64:-0}" != 1 ] && [ "$(uname -m)" = x86_64 ]; then
  echo "== aarch64 cross build (NEON), tests under qemu-aarch64"
  cmake -S . -B build-aarch64 -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_TOOLCHAIN_FILE=cmake/toolchains/aarch64-linux-gnu.cmake -DOMNI_BUILD_APPS=OFF -DOMNI_BUILD_BENCH=OFF > /dev/null
  cmake --build build-aarch64 -j "$(nproc)"
  ctest --test-dir build-aarch64 --output-on-failure -j "$(nproc)" "$@"
fi
