# omni-robot on the simulated robot: a 7-joint arm and a 6-DOF hand (sim_arm, sim_hand), the
# synthetic table scene seen by three cameras (head, chest, wrist), and the demo policy that
# scripts/demo.sh trains on episodes recorded from this very scene and exports.
#
#   omni-robot run    --config apps/robot/configs/sim.yaml --duration 10 --output-dir runs/sim
#   omni-robot record --config apps/robot/configs/sim.yaml --output-dir runs/episodes
#   omni-robot replay --config apps/robot/configs/sim.yaml --output-dir runs/replay
#   omni-robot eval   --config apps/robot/configs/sim.yaml --output-dir runs/eval
#
# Size of the demo: the machine this was tuned on has 2 shared CPU cores, where the paper's
# full policy (ResNet18, 3 x 240x320, d_model 512, T = 50) takes 100+ ms per tick, more than
# three 30 Hz periods. The demo policy is the reference model's "tiny" configuration (ResNet18
# structure at width 4, d_model 32) at 3 x 120x160 with a 20-step chunk, so the 30 Hz loop is
# honest here; the cameras deliver 160x120 so no resize is needed. On a bigger machine export
# the full model (converters/torch, --config full) and point policy.model at it.
#
# Relative paths are relative to this file's folder.

cameras:                      # one per model view; names must match the model's camera_names
  - {name: cam_high,  source: synthetic, viewpoint: head,  width: 160, height: 120}
  - {name: cam_chest, source: synthetic, viewpoint: chest, width: 160, height: 120}
  - {name: cam_wrist, source: synthetic, viewpoint: wrist, width: 160, height: 120}

scene:                        # the synthetic world (camera/synthetic_scene.h); every key optional
  name: train                 # the training distribution; variants: sim_new_scene.yaml,
                              #   sim_obstruction.yaml, sim_dynamic.yaml (the paper's test conditions)
  seed: 7                     # episode i of record draws its world from seed + i; eval uses eval.seed
  width: 160                  # default view size
  height: 120
  object: {region: [-0.12, 0.12, 0.36, 0.46]}   # where the apple may lie (x0, x1, y0, y1 metres)
  distractors: {count: [2, 4]}
  lighting: {gain: [0.9, 1.1]}
  # the rest state: the hand above the table, open (the arm's initial position below matches)
  home: [0.0, 0.5991, 0.0, 2.0957, 0.0, 0.0, 0.0, 0, 0, 0, 0, 0, 0]

robot:
  limbs:
    - driver: sim_arm         # first-order position tracker on the loop clock (robot/sim_limb.cpp)
      name: right_arm
      dof: 7
      initial: [0.0, 0.5991, 0.0, 2.0957, 0.0, 0.0, 0.0]   # radians (= scene.home)
      time_constant_s: 0.05   # tracking lag of the simulated motors
      max_velocity: 3.0       # rad/s, the simulated motors' own limit
      limits:                 # per joint, radians
        lower: [-2.9, -1.5, -2.9, -0.1, -2.9, -2.9, -2.9]
        upper: [ 2.9,  2.0,  2.9,  2.7,  2.9,  2.9,  2.9]
        max_step: 0.05        # largest change of one command (rad; at 100 Hz = 5 rad/s)
        max_velocity: 1.5     # the smoothed trajectory's limits: rad/s ...
        max_acceleration: 8.0 # ... and rad/s^2
    - driver: sim_hand
      name: right_hand
      dof: 6
      initial: [0, 0, 0, 0, 0, 0]  # normalized: 0 open ... 1 closed
      time_constant_s: 0.08
      max_velocity: 2.0
      limits:
        lower: [0, 0, 0, 0, 0, 0]
        upper: [1, 1, 1, 1, 1, 1]
        max_step: 0.05
        max_velocity: 1.5
        max_acceleration: 10.0

policy:
  model: ../../../build/demo/omniadapt_demo.omni   # written by scripts/demo.sh
  task: pick                  # one of the model's task_names (--task overrides); given here or with
                              #   --task it wins over the task interpreter's task (leave it out to
                              #   let task.interpreter choose; absent both: the model's first task)
  dabn: freeze                # freeze | adapt (--dabn overrides)
  threads: 1                  # runtime threads for one inference (the other core draws the scene)

task:                         # the task interpreter (task/task_interpreter.h): at start, the instruction
                              #   and the first frames -> the masking prompts per view, the policy's task
                              #   and a rationale (printed, in metrics.json / eval.json, on the first
                              #   annotated frame)
  name: pick up the apple     # free text for the report (record: each episode's task attribute)
  keep: [hand, apple]         # masking prompts, what stays visible: the rules backend's answer without
                              #   an instruction or when no rule matches it
  # instruction: pick up the red apple   # the task in words (--instruction TEXT overrides); absent:
                              #   the rules answer `keep` and no task (as before: policy.task runs)
  interpreter:
    backend: rules            # rules (offline: the table below) | openai (a vision-language model)
    fallback: none            # none: a failed interpretation (timeout, HTTP error, refusal, an answer
                              #   that is not JSON or breaks the schema, a task the model does not
                              #   have) ends the run with exit 1 | rules: the rules answer instead,
                              #   with a warning and the reason in the interpretation
    rules:                    # keywords -> prompts and task; the first rule with one of its keywords
                              #   in the instruction wins (whole words, any case); none: `keep`
      # - {keywords: [apple, fruit], keep: [hand, apple], task: pick}   # task: optional, one of
      # - {keywords: [mug, cup], keep: [hand, mug]}                    #   the model's task_names
    # openai:                 # any OpenAI-compatible chat-completions endpoint that takes images
    #                         #   (read only with backend: openai; task/openai_backend.h)
    #   base_url: https://api.openai.com/v1   # POST {base_url}/chat/completions
    #   model: gpt-4o-mini
    #   api_key_env: OPENAI_API_KEY         # the variable holding the key ("": send none); never logged
    #   timeout_s: 30                       # the whole request, connecting included
    #   vocabulary: [hand, apple, red, skin]  # optional: the only prompts the answer may use (those
    #                                       #   masking.segmenter knows); absent: any words

masking:                      # vision/image_pipeline.h
  mode: background            # keep hand + object (the paper's best) | object | hand | none
  hand_dilation_px: 5         # the paper's 15 px is for 640x480; 5 px at 160x120
  segmenter: {kind: color}    # built-in colour prompts for "hand" (skin) and "apple" (red)
  tracker: {kind: flow}       # block-matching motion warp + disk clean-up (farneback: OpenCV dense flow, allocates)
  consistency:                # inter-view check: a view whose mask disagrees with the others is re-segmented
    min_iou: 0.65
    masks: object             # compare the object masks: the hand is above the table plane, off the homography
    plane_to_view:            # table plane (metres) -> pixels at 160x120, the calibration of the fixed views
      cam_high:  [144, 49.1152, 71.5679, 0, -76.8303, 99.1426, 0, 0.613941, 0.894599]
      cam_chest: [144, 62.3113, 51.0467, 0, -43.5774, 78.9249, 0, 0.778891, 0.638084]

smoothing:
  ensemble_k: 0.01            # ACT temporal ensembling: weights exp(-k i), i = 0 the oldest

rates:
  camera_hz: 30
  policy_hz: 30
  command_hz: 100

safety:
  watchdog:
    action_deadline_s: 0.2    # hold when no fresh chunk for this long (6 policy periods)
    max_inference_s: 0.1      # drop a chunk whose mask + inference took longer
    stale_camera_periods: 2   # a frame older than 2 camera periods is stale: the tick is skipped
    reconnect_every_s: 0.5    # retry a lost robot link this often

loop:
  clock: realtime             # realtime | simulated (deterministic: same input, same actions)
  realtime_priority: 0        # > 0: SCHED_FIFO for the loop threads (needs CAP_SYS_NICE): command at N,
                              #   capture N-1, policy and the runtime's workers N-2
  # cpu_affinity: {command: [1], capture: [0], policy: [0]}   # pin loop threads (absent: any CPU)
  policy_offset_s: 0.005      # the policy tick runs this long after the capture tick

outputs:
  video: true                 # annotated.avi: views + masks + attention + the action chunk
  snapshot_every: 90          # a PNG every 90 policy ticks (3 s)
  actions: true               # actions.npy: every command sent
  histogram: true             # latency_histogram.png

record:                       # omni-robot record (record/record_mode.cpp)
  episodes: 50                # the paper's count of demonstrations for picking apples
  episode_s: 6                # the scripted expert picks and lifts in about 4 s
  teleop: auto                # scripted (the closed-loop expert) with the synthetic scene and simulated limbs
  store: masked               # frames as the policy sees them (masking above), so training matches inference

eval:                         # omni-robot eval (eval/eval_mode.cpp)
  trials: 20
  seed: 1000                  # trial i's world: seed 1000 + i (held out: record uses 7 ... 56)
  time_limit_s: 10
  video_trials: 2             # annotated.avi shows the first two trials

replay:                       # omni-robot replay (record/replay_mode.cpp)
  episodes: ../../../build/demo/episodes   # what scripts/demo.sh records
  max_steps: 150              # per episode (0 = all)
  calibration: 0              # N > 0: also write N policy inputs to calibration/ for
                              #   omni-convert --precision auto --calibrate DIR/calibration
