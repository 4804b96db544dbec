# The paper's "obstructive grasp": a block stands in front of the apple (between the robot and
# it), hiding part of it from the fixed views (it is drawn, it does not collide).
#   omni-robot eval --config apps/robot/configs/sim_obstruction.yaml --output-dir runs/eval_obstruction

extends: sim.yaml

scene:
  name: obstruction
  seed: 7
  width: 160
  height: 120
  object: {region: [-0.12, 0.12, 0.36, 0.46]}
  home: [0.0, 0.5991, 0.0, 2.0957, 0.0, 0.0, 0.0, 0, 0, 0, 0, 0, 0]
  distractors: {count: [2, 4]}
  lighting: {gain: [0.9, 1.1]}
  obstruction: {enabled: true, size: 0.05, height: 0.09}
