# The paper's "new scene": table, floor and lighting colours and the distractor set outside
# the training range (sim.yaml's scene is the training distribution). The apple and the hand
# keep their colours, under another light: the pixels the policy sees change too.
#   omni-robot eval --config apps/robot/configs/sim_new_scene.yaml --output-dir runs/eval_new_scene

extends: sim.yaml

scene:
  name: new_scene
  seed: 7
  width: 160
  height: 120
  object: {region: [-0.12, 0.12, 0.36, 0.46]}
  home: [0.0, 0.5991, 0.0, 2.0957, 0.0, 0.0, 0.0, 0, 0, 0, 0, 0, 0]
  table_color: [110, 150, 175]
  floor_color: [40, 60, 95]
  distractors: {count: [4, 6], size: 0.06, colors: [40, 200, 220, 160, 60, 160, 200, 200, 60]}
  lighting: {gain: [0.7, 0.8], tint: [12, 0, -8]}
