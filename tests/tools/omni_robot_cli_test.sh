#!/usr/bin/env bash
# omni-robot as a user meets it: help, usage errors, config errors that name the key, and a
# short simulated run of the tiny golden policy on the simulated robot and synthetic scene.
# usage: omni_robot_cli_test.sh OMNI_ROBOT OMNI_CONVERT GOLDEN_DIR
set -u
ROBOT=$1
CONVERT=$2
G=$3
. "$(dirname "$0")/cli_expect.sh"

expect 0 "usage: omni-robot run\|record\|replay\|eval" -- "$ROBOT" --help
expect 0 "usage: omni-robot run --config" -- "$ROBOT" run --help
expect 0 "usage: omni-robot record" -- "$ROBOT" record --help
expect 0 "usage: omni-robot replay" -- "$ROBOT" replay --help
expect 0 "usage: omni-robot eval" -- "$ROBOT" eval --help
expect 2 "--trials takes a whole number >= 1, got '0'" -- "$ROBOT" eval --config x.yaml --trials 0
expect 2 "--seed takes a whole number >= 0, got 'x'" -- "$ROBOT" eval --config x.yaml --seed x
expect 2 "no mode given" -- "$ROBOT"
expect 2 "unknown mode 'fly'" -- "$ROBOT" fly
expect 2 "no config given" -- "$ROBOT" run
expect 2 "unknown option '--bogus'" -- "$ROBOT" run --config x.yaml --bogus
expect 2 "--config needs a value" -- "$ROBOT" run --config
expect 2 "--dabn takes freeze or adapt, got 'warm'" -- "$ROBOT" run --config x.yaml --dabn warm
expect 2 "--duration takes seconds" -- "$ROBOT" run --config x.yaml --duration soon
expect 2 "config: $T/missing.yaml: cannot read the file" -- "$ROBOT" run --config "$T/missing.yaml"

"$CONVERT" "$G/act.onnx" -o "$T/tiny.omni" > /dev/null || fail "omni-convert failed"
# The tiny policy (views cam_high and cam_wrist at 32x40) on the simulated robot.
cat > "$T/tiny.yaml" <<YAML
cameras:
  - {name: cam_high, source: synthetic, viewpoint: head, width: 80, height: 64}
  - {name: cam_wrist, source: synthetic, viewpoint: wrist, width: 80, height: 64}
scene: {seed: 3, width: 80, height: 64}
robot:
  limbs:
    - {driver: sim_arm, name: arm, limits: {lower: [-3, -3, -3, -3, -3, -3, -3], upper: [3, 3, 3, 3, 3, 3, 3], max_step: 0.5}}
    - {driver: sim_hand, name: hand, limits: {lower: [-3, -3, -3, -3, -3, -3], upper: [3, 3, 3, 3, 3, 3], max_step: 0.5}}
policy: {model: tiny.omni, task: task_a}
task: {keep: [hand, apple]}
masking: {mode: background, hand_dilation_px: 3}
loop: {clock: simulated}
outputs: {snapshot_every: 0}
YAML
printf 'rates: {policy_hz: 30, comand_hz: 100}\n' > "$T/typo.yaml"
printf 'robott: {}\n' > "$T/top_typo.yaml"
printf 'rates: [1, 2\n' > "$T/syntax.yaml"

expect 2 "config: unknown config key\(s\): rates.comand_hz" -- "$ROBOT" run --config "$T/typo.yaml"
expect 2 "config: unknown config key\(s\): robott" -- "$ROBOT" run --config "$T/top_typo.yaml"
expect 2 "config: $T/syntax.yaml: line [0-9]+" -- "$ROBOT" run --config "$T/syntax.yaml"
expect 2 "config: rates.policy_hz: expected a number, got 'fast'" -- "$ROBOT" run --config "$T/tiny.yaml" --set rates.policy_hz=fast
expect 2 "config: rates.command_hz: must be a rate from 0.1 to 10000 Hz" -- "$ROBOT" run --config "$T/tiny.yaml" --set rates.command_hz=0
expect 2 "config: --set 'rates': expected key.path=value" -- "$ROBOT" run --config "$T/tiny.yaml" --set rates
expect 2 "config: loop.clock: 'wall' is not one of: realtime, simulated" -- "$ROBOT" run --config "$T/tiny.yaml" --set loop.clock=wall
expect 2 "config: policy.model: no such file: .*nowhere.omni" -- "$ROBOT" run --config "$T/tiny.yaml" --set policy.model=nowhere.omni
expect 2 "config: policy.task: .*task_a" -- "$ROBOT" run --config "$T/tiny.yaml" --task juggle
expect 2 "config: robot.limbs\[0\].limits.lower: has 1 values, the limb has 7 DOF" -- \
  "$ROBOT" run --config "$T/tiny.yaml" --set "robot.limbs=[{driver: sim_arm, name: a, limits: {lower: [0], upper: [1]}}]"
expect 2 "config: robot.limbs: the limbs have 7 DOF in all, the model's state_dim is 13" -- \
  "$ROBOT" run --config "$T/tiny.yaml" --set "robot.limbs=[{driver: sim_arm, name: a, limits: {lower: [-1,-1,-1,-1,-1,-1,-1], upper: [1,1,1,1,1,1,1]}}]"
expect 2 "config: cameras\[1\].name: 'cam_chest' is not a view of the model \(its views: cam_high, cam_wrist\)" -- \
  "$ROBOT" run --config "$T/tiny.yaml" --set "cameras=[{name: cam_high, source: synthetic, viewpoint: head}, {name: cam_chest, source: synthetic, viewpoint: chest}]"
expect 2 "config: cameras: no camera for the model's view 'cam_wrist'" -- \
  "$ROBOT" run --config "$T/tiny.yaml" --set "cameras=[{name: cam_high, source: synthetic, viewpoint: head}]"
head -c 2000 /dev/urandom > "$T/garbage.omni"
expect 1 "omni-robot: error: " -- "$ROBOT" run --config "$T/tiny.yaml" --set policy.model=garbage.omni

# A real run: 1 s of simulated time, then the latency table and the files.
expect 0 "camera->command" -- "$ROBOT" run --config "$T/tiny.yaml" --duration 1 --output-dir "$T/run1" --quiet
for f in metrics.json actions.npy latency_histogram.png annotated.avi; do
  [ -s "$T/run1/$f" ] || fail "run did not write $f"
done
grep -q '"deadline_misses"' "$T/run1/metrics.json" || fail "metrics.json has no deadline misses"
expect 0 "video: $T/run2/annotated.avi" -- "$ROBOT" run --config "$T/tiny.yaml" --duration 1 --output-dir "$T/run2" --quiet
cmp -s "$T/run1/actions.npy" "$T/run2/actions.npy" || fail "two simulated runs sent different commands"
# outputs.dir is relative to the config's folder; --output-dir (above) to the working folder.
expect 0 "metrics: $T/from_config/metrics.json" -- "$ROBOT" run --config "$T/tiny.yaml" --duration 0.3 --set outputs.dir=from_config --quiet
expect 0 "task task_b" -- "$ROBOT" run --config "$T/tiny.yaml" --task task_b --dabn adapt --duration 0.5 --output-dir "$T/run3"

# The task interpreter: --instruction through a rules table; without policy.task the
# interpreter's task runs, with it policy.task wins; the interpretation is in metrics.json.
RULES='task.interpreter.rules=[{keywords: [apple], keep: [hand, apple], task: task_b}]'
expect 0 "task task_b" -- "$ROBOT" run --config "$T/tiny.yaml" --set "policy={model: tiny.omni}" --set "$RULES" \
  --instruction "Pick up the APPLE" --duration 0.3 --output-dir "$T/run4"
grep -q '"task_interpretation": {.*"interpreted_task":"task_b"' "$T/run4/metrics.json" || fail "metrics.json lacks the interpretation"
expect 0 "rules[[]0[]] matched 'apple'" -- "$ROBOT" run --config "$T/tiny.yaml" --set "$RULES" --instruction "the apple" \
  --duration 0.3 --output-dir "$T/run5"
expect 0 "task: task_a \(policy.task\), the interpreter said task_b" -- "$ROBOT" run --config "$T/tiny.yaml" --set "$RULES" \
  --instruction "the apple" --duration 0.3 --output-dir "$T/run5"
expect 2 "--instruction needs a value" -- "$ROBOT" run --config x.yaml --instruction
expect 2 "--instruction is for run, record and eval" -- "$ROBOT" replay --config x.yaml --instruction "the apple"
expect 2 "config: task.interpreter.rules\[0\].task: the model has no task 'juggle' \(its tasks: task_a, task_b\)" -- \
  "$ROBOT" run --config "$T/tiny.yaml" --set "task.interpreter.rules=[{keywords: [apple], keep: [hand], task: juggle}]" \
  --instruction "the apple" --duration 0.3 --output-dir "$T/run6"
expect 2 "config: task.instruction: missing: the openai backend interprets an instruction" -- \
  "$ROBOT" run --config "$T/tiny.yaml" --set task.interpreter.backend=openai
# An endpoint nobody answers at: exit 1 naming the backend, or the rules with fallback: rules.
OPENAI="task.interpreter={backend: openai, openai: {base_url: 'http://127.0.0.1:9/v1', model: m, api_key_env: '', timeout_s: 5}}"
expect 1 "omni-robot: error: task interpreter \(openai\): .*127.0.0.1:9/v1/chat/completions.*fallback: none" -- \
  "$ROBOT" run --config "$T/tiny.yaml" --set "$OPENAI" --instruction "the apple" --duration 0.3 --output-dir "$T/run7"
expect 0 "warning: task interpreter \(openai\): .*using the rules instead" -- "$ROBOT" run --config "$T/tiny.yaml" \
  --set "$OPENAI" --set task.interpreter.fallback=rules --instruction "the apple" --duration 0.3 --output-dir "$T/run8"
grep -q '"fell_back":true' "$T/run8/metrics.json" || fail "metrics.json does not say the rules stood in"

# eval: 2 short trials (the untrained tiny policy: no rate is judged, only the machinery).
expect 0 "success +2 +[0-9]+ " -- "$ROBOT" eval --config "$T/tiny.yaml" --trials 2 --seed 5 --set eval.time_limit_s=1 --output-dir "$T/eval"
for f in eval.json trials.png annotated.avi; do
  [ -s "$T/eval/$f" ] || fail "eval did not write $f"
done
grep -q '"seeds": \[' "$T/eval/eval.json" || fail "eval.json has no seeds"
expect 0 "eval: trial 2/2 seed 6" -- "$ROBOT" eval --config "$T/tiny.yaml" --trials 2 --seed 5 --set eval.time_limit_s=1 --output-dir "$T/eval2"
cmp -s "$T/eval/eval.json" <(sed "s|$T/eval2|$T/eval|g" "$T/eval2/eval.json") || fail "two evals of the same seeds differ"
printf 'policy: {model: tiny.omni}\n' > "$T/no_scene.yaml"
expect 2 "config: scene: missing" -- "$ROBOT" eval --config "$T/no_scene.yaml"
expect 2 "config: eval.actor: 'human' is not one of: policy, expert" -- "$ROBOT" eval --config "$T/tiny.yaml" --set eval.actor=human

if [ "$failures" -eq 0 ]; then echo "omni-robot CLI: all checks passed"; else echo "omni-robot CLI: $failures failed"; exit 1; fi
