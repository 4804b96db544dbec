#!/usr/bin/env bash
# bench/ab_libs.sh as a user meets it: help, bad arguments, and a real A/B of one library
# against itself on the demo model.
# usage: ab_libs_cli_test.sh AB_LIBS OMNI_RUN OMNI_DEMO_MODEL LIBOMNI
set -u
AB=$1
RUN=$2
DEMO=$3
LIB=$4
. "$(dirname "$0")/cli_expect.sh"

expect 0 "usage: bench/ab_libs.sh" -- bash "$AB" --help
expect 2 "usage: bench/ab_libs.sh" -- bash "$AB"
expect 2 "unknown option --bogus" -- bash "$AB" --bogus a b c
mkdir -p "$T/a" "$T/empty"
cp "$LIB" "$T/a/"
expect 2 "no libomni.so in $T/empty" -- bash "$AB" --omni-run "$RUN" "$T/a" "$T/empty" x.omni
expect 2 "no omni-run at $T/none" -- bash "$AB" --omni-run "$T/none" "$T/a" "$T/a" x.omni

expect 0 "wrote $T/demo.omni" -- "$DEMO" -o "$T/demo.omni" --size 32
expect 0 "sum over steps of each step's smallest median: old [0-9.]+ ms, new [0-9.]+ ms" -- \
  bash "$AB" --omni-run "$RUN" --runs 2 --rounds 2 "$T/a" "$T/a" "$T/demo.omni"
threads=1
[ "$(nproc)" -ge 2 ] && threads=2
expect 0 "old +[0-9.]+ +new +[0-9.]+ +Conv '" -- \
  bash "$AB" --omni-run "$RUN" --runs 2 --rounds 1 --threads "$threads" "$T/a" "$T/a" "$T/demo.omni" --random-inputs --seed 3
expect 1 "" -- bash "$AB" --omni-run "$RUN" --runs 2 --rounds 1 "$T/a" "$T/a" "$T/missing.omni"

if [ "$failures" -eq 0 ]; then echo "ab_libs.sh CLI: all checks passed"; else echo "ab_libs.sh CLI: $failures failed"; exit 1; fi
