# The paper's "dynamic impact": the apple is pushed once, mid-reach (when the palm first comes
# within 12 cm of it), by 3-5 cm in a seeded direction.
#   omni-robot eval --config apps/robot/configs/sim_dynamic.yaml --output-dir runs/eval_dynamic

extends: sim.yaml

scene:
  name: dynamic
  seed: 7
  width: 160
  height: 120
  object: {region: [-0.12, 0.12, 0.36, 0.46]}
  home: [0.0, 0.5991, 0.0, 2.0957, 0.0, 0.0, 0.0, 0, 0, 0, 0, 0, 0]
  distractors: {count: [2, 4]}
  lighting: {gain: [0.9, 1.1]}
  push: {enabled: true, at_distance: 0.12, distance: [0.03, 0.05]}
