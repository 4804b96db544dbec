# A second training scene (the paper's "Scene 2": it trains on 25 demonstrations in each of
# two scenes and tests in a third). Another table, floor and light than sim.yaml's, inside
# neither sim.yaml's range nor sim_new_scene.yaml's, and its own worlds (seed 500 ...).
# scripts/experiments.py's two_scenes row records here and trains it as a second DABN task.
#   omni-robot record --config apps/robot/configs/sim_scene2.yaml --output-dir runs/episodes_scene2

extends: sim.yaml

scene:
  name: scene2
  seed: 500
  width: 160
  height: 120
  object: {region: [-0.12, 0.12, 0.36, 0.46]}
  home: [0.0, 0.5991, 0.0, 2.0957, 0.0, 0.0, 0.0, 0, 0, 0, 0, 0, 0]
  table_color: [125, 150, 135]
  floor_color: [85, 70, 55]
  distractors: {count: [3, 5], colors: [60, 160, 60, 200, 90, 40, 160, 160, 60]}
  lighting: {gain: [1.05, 1.2], tint: [0, 6, 0]}
