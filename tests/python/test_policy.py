"""omni.OmniPolicy (the LeRobot-style wrapper) and omni.replay: ACT's temporal ensembling, the
observation checks, and a replay of a recorded episode byte for byte the same as omni-robot's."""

import math
import os
import subprocess
import sys
import unittest

import numpy as np

from _support import BIN, GOLDEN, golden_model, omni, scratch_dir

# The tiny golden policy's views at its own size on the simulated robot; frames as recorded.
TINY_CONFIG = """\
cameras:
  - {name: cam_high, source: synthetic, viewpoint: head, width: 40, height: 32}
  - {name: cam_wrist, source: synthetic, viewpoint: wrist, width: 40, height: 32}
scene: {seed: 3, width: 40, height: 32}
robot:
  limbs:
    - {driver: sim_arm, name: arm, limits: {lower: [-3, -3, -3, -3, -3, -3, -3], upper: [3, 3, 3, 3, 3, 3, 3], max_step: 0.5}}
    - {driver: sim_hand, name: hand, limits: {lower: [-3, -3, -3, -3, -3, -3], upper: [3, 3, 3, 3, 3, 3], max_step: 0.5}}
policy: {model: %s, task: task_b}
masking: {mode: none}
loop: {clock: simulated}
record: {episodes: 2, episode_s: 1.5}
outputs: {snapshot_every: 0, video: false}
"""


def golden_observation():
    images = np.load(os.path.join(GOLDEN, "images.npy"))[0]  # [views, 3, H, W]
    return {"observation.images.cam_high": images[0].transpose(1, 2, 0),  # H x W x 3, as ACT stores them
            "cam_wrist": images[1],                                      # 3 x H x W under the bare name
            "observation.state": np.load(os.path.join(GOLDEN, "qpos.npy"))[0].astype(np.float64)}


class TemporalEnsemblerTest(unittest.TestCase):
    def test_weights_follow_prediction_age_oldest_first(self):
        e = omni.TemporalEnsembler(chunk_size=3, action_dim=1, k=0.5)
        self.assertIsNone(e.action_at(0))
        self.assertTrue(e.add(0, [[1.0], [2.0], [3.0]]))
        self.assertTrue(e.add(1, [[10.0], [20.0], [30.0]]))
        self.assertFalse(e.add(1, [[0.0], [0.0], [0.0]]))  # not newer: ignored
        self.assertEqual(e.action_at(0)[0], 1.0)
        w0, w1 = 1.0, math.exp(-0.5)
        self.assertAlmostEqual(e.action_at(1)[0], (w0 * 2 + w1 * 10) / (w0 + w1), places=12)
        self.assertTrue(e.add(2, [[100.0], [200.0], [300.0]]))
        self.assertTrue(e.add(3, [[1000.0], [0.0], [0.0]]))  # the chunk from step 0 no longer covers anything
        self.assertEqual(len(e.chunks), 3)
        self.assertAlmostEqual(e.action_at(3)[0], (30 + w1 * 200 + math.exp(-1.0) * 1000) / (1 + w1 + math.exp(-1.0)),
                               places=9)
        e.clear()
        self.assertIsNone(e.action_at(3))
        with self.assertRaises(ValueError):
            omni.TemporalEnsembler(3, 1, k=-1)


class OmniPolicyTest(unittest.TestCase):
    def test_select_action_is_the_models_chunk_then_its_ensemble(self):
        policy = omni.OmniPolicy(golden_model("act"), task="task_a")
        self.assertEqual(policy.camera_names, ["cam_high", "cam_wrist"])
        session = omni.Session(golden_model("act"))
        session.set_task("task_a")
        obs = golden_observation()
        chunk = session.run({"images": np.load(os.path.join(GOLDEN, "images.npy")),
                             "qpos": np.load(os.path.join(GOLDEN, "qpos.npy"))})["actions"][0]
        first = policy.select_action(obs)
        self.assertEqual(first.dtype, np.float64)
        np.testing.assert_array_equal(first, chunk[0].astype(np.float64))
        second = policy.select_action(obs)  # the same chunk again: step 1 averages its [1] and [0]
        w = math.exp(-0.01)
        c = chunk.astype(np.float64)
        np.testing.assert_allclose(second, (c[1] + w * c[0]) / (1 + w), rtol=1e-12)
        policy.reset()
        np.testing.assert_array_equal(policy.select_action(obs), first)

    def test_observations_are_checked(self):
        policy = omni.OmniPolicy(golden_model("act"))
        obs = golden_observation()
        del obs["cam_wrist"]
        with self.assertRaisesRegex(KeyError, "cam_wrist"):
            policy.select_action(obs)
        obs = golden_observation()
        obs["cam_wrist"] = np.zeros((16, 20, 3), np.uint8)
        with self.assertRaisesRegex(ValueError, "32x40x3"):
            policy.select_action(obs)
        obs = golden_observation()
        obs["cam_wrist"] = obs["cam_wrist"].astype(np.float32)
        with self.assertRaisesRegex(ValueError, "uint8"):
            policy.select_action(obs)
        with self.assertRaisesRegex(omni.Error, "task_z"):
            omni.OmniPolicy(golden_model("act"), task="task_z")


class ReplayTest(unittest.TestCase):
    def test_replay_through_the_wrapper_is_byte_for_byte_omni_robots(self):
        work = scratch_dir(self)
        config = os.path.join(work, "tiny.yaml")
        with open(config, "w") as f:
            f.write(TINY_CONFIG % golden_model("act"))
        robot = os.path.join(BIN, "omni-robot")
        subprocess.run([robot, "record", "--config", config, "--output-dir", os.path.join(work, "episodes"), "--quiet"],
                       check=True)
        episodes = sorted(os.path.join(work, "episodes", f) for f in os.listdir(os.path.join(work, "episodes"))
                          if f.endswith(".hdf5"))
        self.assertEqual(len(episodes), 2)
        subprocess.run([robot, "replay", "--config", config, "--set", f"replay.episodes={os.path.join(work, 'episodes')}",
                        "--set", "replay.actions=true", "--output-dir", os.path.join(work, "cpp"), "--quiet"], check=True)
        env = dict(os.environ, PYTHONPATH=os.path.dirname(os.path.dirname(omni.__file__)))
        py = subprocess.run([sys.executable, "-m", "omni.replay", golden_model("act"), *episodes, "--task", "task_b",
                             "--output-dir", os.path.join(work, "py")], check=True, capture_output=True, text=True, env=env)
        self.assertIn("MAE first", py.stdout)
        for i in range(2):
            with open(os.path.join(work, "cpp", f"replay_actions_{i}.npy"), "rb") as a, \
                    open(os.path.join(work, "py", f"replay_actions_{i}.npy"), "rb") as b:
                cpp, ours = a.read(), b.read()
            self.assertGreater(len(cpp), 1000)
            self.assertEqual(cpp, ours, f"episode {i}: omni.replay and omni-robot replay differ")

    def test_replay_help_and_a_wrong_episode(self):
        env = dict(os.environ, PYTHONPATH=os.path.dirname(os.path.dirname(omni.__file__)))
        help_text = subprocess.run([sys.executable, "-m", "omni.replay", "--help"], check=True, capture_output=True,
                                   text=True, env=env).stdout
        self.assertIn("replay_actions_", help_text)
        bad = subprocess.run([sys.executable, "-m", "omni.replay", golden_model("act"), "/nonexistent/episode.hdf5"],
                             capture_output=True, text=True, env=env)
        self.assertEqual(bad.returncode, 1)
        self.assertIn("omni.replay: /nonexistent/episode.hdf5", bad.stderr)
        self.assertNotIn("Traceback", bad.stderr)


if __name__ == "__main__":
    unittest.main()
