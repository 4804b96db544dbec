import os
import tempfile
import unittest

import _support  # noqa: F401
import h5py
import numpy as np
import torch

from omniadapt.data import EpisodeDataset, normalization_stats, random_shift
from omniadapt.synthetic import write_synthetic_episodes

CAMS = ["cam_high", "cam_wrist"]


def translate(view, dy, dx):
    """view [C, H, W] moved down dy, right dx px; uncovered pixels 0."""
    out = torch.zeros_like(view)
    h, w = view.shape[1:]
    out[:, max(dy, 0):h + min(dy, 0), max(dx, 0):w + min(dx, 0)] = \
        view[:, max(-dy, 0):h + min(-dy, 0), max(-dx, 0):w + min(-dx, 0)]
    return out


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

    def test_batch_equals_stacked_items(self):
        ds = EpisodeDataset(self.paths, CAMS, chunk_size=4)
        self.assertEqual(ds.episode.tolist(), [0] * 6 + [1] * 6)
        indices = [11, 0, 4, 4, 7]  # repeats, both episodes, padded chunks
        batch = ds.batch(indices)
        for b, i in enumerate(indices):
            for key, value in ds[i].items():
                torch.testing.assert_close(batch[key][b], value, atol=0, rtol=0)

    def test_random_shift(self):
        rng = np.random.default_rng(0)
        images = torch.from_numpy(rng.integers(1, 256, (3, 2, 3, 16, 20), dtype=np.uint8))
        out = random_shift(images, np.random.default_rng(1))
        self.assertEqual(out.shape, images.shape)
        self.assertEqual(out.dtype, torch.uint8)
        self.assertFalse(torch.equal(out, images))
        torch.testing.assert_close(random_shift(images, np.random.default_rng(1)), out)
        for view, moved in zip(images.reshape(-1, 3, 16, 20), out.reshape(-1, 3, 16, 20)):
            # each view is its input translated by some (dy, dx) within 4 px, zeros elsewhere
            self.assertTrue(any(torch.equal(moved, translate(view, dy, dx))
                                for dy in range(-4, 5) for dx in range(-4, 5)))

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
