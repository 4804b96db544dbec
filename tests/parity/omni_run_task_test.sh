#!/usr/bin/env bash
# omni-run's --task and --dabn on the converted golden policy, as a user meets them.
# usage: omni_run_task_test.sh OMNI_CONVERT OMNI_RUN GOLDEN_DIR
set -u
CONVERT=$1
RUN=$2
G=$3
. "$(dirname "$0")/../tools/cli_expect.sh"

expect 0 "--task NAME" -- "$RUN" --help
expect 0 "--dabn freeze\|adapt" -- "$RUN" --help
expect 2 "--dabn takes freeze or adapt, got 'warm'" -- "$RUN" x.omni --dabn warm
expect 2 "--task needs a value" -- "$RUN" x.omni --task

"$CONVERT" "$G/act.onnx" -o "$T/act.omni" > /dev/null || fail "omni-convert failed"
IN=(--input "images=$G/images.npy" --input "qpos=$G/qpos.npy")
expect 0 "task: task_b  dabn: freeze" -- "$RUN" "$T/act.omni" "${IN[@]}" --task task_b --runs 1 --output-dir "$T/named"
expect 0 "latency" -- "$RUN" "$T/act.omni" "${IN[@]}" --input "task=$G/task_1.npy" --runs 1 --output-dir "$T/raw"
cmp -s "$T/named/actions.npy" "$T/raw/actions.npy" || fail "--task task_b differs from the task input 1"
expect 0 "latency" -- "$RUN" "$T/act.omni" "${IN[@]}" --task task_a --runs 1 --output-dir "$T/a"
cmp -s "$T/named/actions.npy" "$T/a/actions.npy" && fail "task_a and task_b gave the same actions"

# adapt: each run normalizes with its own batch statistics (and updates the running ones),
# so on one repeated frame every run gives the same actions, which are not the frozen ones.
expect 0 "dabn: adapt" -- "$RUN" "$T/act.omni" "${IN[@]}" --task task_a --dabn adapt --runs 1 --output-dir "$T/adapt1"
expect 0 "dabn: adapt" -- "$RUN" "$T/act.omni" "${IN[@]}" --task task_a --dabn adapt --runs 3 --output-dir "$T/adapt3"
cmp -s "$T/adapt1/actions.npy" "$T/adapt3/actions.npy" || fail "adapt mode: 2 and 4 runs on one frame differ"
cmp -s "$T/a/actions.npy" "$T/adapt1/actions.npy" && fail "adapt and freeze gave the same actions"
expect 0 "dabn: freeze" -- "$RUN" "$T/act.omni" "${IN[@]}" --task task_a --dabn freeze --runs 3 --output-dir "$T/freeze3"
cmp -s "$T/a/actions.npy" "$T/freeze3/actions.npy" || fail "freeze mode: 2 and 4 runs differ"

expect 1 "no task named 'task_c' \(its tasks: 'task_a', 'task_b'\)" -- "$RUN" "$T/act.omni" "${IN[@]}" --task task_c
expect 1 "--task and --input task=... both set the task" -- \
  "$RUN" "$T/act.omni" "${IN[@]}" --input "task=$G/task_1.npy" --task task_a
expect 1 "task int64\[1\]" -- "$RUN" "$T/act.omni" "${IN[@]}"

[ "$failures" -eq 0 ] && echo "all omni-run --task/--dabn checks passed"
exit $((failures > 0))
