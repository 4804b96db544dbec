import os
import tempfile
import unittest

import _support  # noqa: F401
import h5py
import numpy as np

from omniadapt.data import EpisodeDataset, normalization_stats
from omniadapt.synthetic import write_synthetic_episodes

CAMS = ["cam_high", "cam_wrist"]


class DataTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.paths = write_synthetic_episodes(cls.tmp.name, CAMS, num_episodes=2, length=6,
                                             image_size=(16, 20))

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_layout(self):
        with h5py.File(self.paths[0], "r") as f:
            self.assertTrue(bool(f.attrs["sim"]))
            self.assertEqual(f["/observations/images/cam_high"].shape, (6, 16, 20, 3))
            self.assertEqual(f["/observations/images/cam_high"].dtype, np.uint8)
            self.assertEqual(f["/observations/qpos"].shape, (6, 13))
            self.assertEqual(f["/action"].shape, (6, 13))

    def test_item_and_padding(self):
        ds = EpisodeDataset(self.paths, CAMS, chunk_size=4, task_index=1)
        self.assertEqual(len(ds), 12)
        with h5py.File(self.paths[0], "r") as f:
            action = f["/action"][()]
            qpos = f["/observations/qpos"][()]
            cam = f["/observations/images/cam_wrist"][()]
        item = ds[1]
        self.assertEqual(tuple(item["images"].shape), (2, 3, 16, 20))
        np.testing.assert_array_equal(item["images"][1].numpy(), cam[1].transpose(2, 0, 1))
        np.testing.assert_array_equal(item["qpos"].numpy(), qpos[1])
        np.testing.assert_array_equal(item["actions"].numpy(), action[1:5])
        self.assertFalse(item["is_pad"].any())
        self.assertEqual(int(item["task"]), 1)
        last = ds[4]  # t = 4 of a 6-step episode: 2 real actions, 2 padded
        np.testing.assert_array_equal(last["is_pad"].numpy(), [False, False, True, True])
        np.testing.assert_array_equal(last["actions"][:2].numpy(), action[4:6])
        np.testing.assert_array_equal(last["actions"][2:].numpy(), np.stack([action[5]] * 2))

    def test_cli(self):
        from omniadapt.synthetic import main
        out = os.path.join(self.tmp.name, "cli")
        self.assertEqual(main([out, "--episodes", "1", "--length", "3", "--image-size", "8x10"]), 0)
        ds = EpisodeDataset([os.path.join(out, "episode_0.hdf5")], CAMS, chunk_size=2)
        self.assertEqual(tuple(ds[2]["images"].shape), (2, 3, 8, 10))
        self.assertEqual(ds[2]["is_pad"].tolist(), [False, True])

    def test_stats(self):
        s = normalization_stats(self.paths)
        self.assertEqual(s["state_mean"].shape, (13,))
        self.assertTrue((s["action_std"] >= 1e-2).all())


if __name__ == "__main__":
    unittest.main()
