import os
import tempfile
import unittest

import _support
import torch

from omniadapt import tiny_config
from omniadapt.checkpoint import load_checkpoint, save_checkpoint
from omniadapt.dabn import dabn_modules
from omniadapt.synthetic import write_synthetic_episodes
from omniadapt.train import main as train_main, train


class TrainTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cfg = tiny_config()
        cls.dirs = {}
        for k, name in enumerate(["pick", "pour"]):
            d = os.path.join(cls.tmp.name, name)
            write_synthetic_episodes(d, cfg.camera_names, num_episodes=2, length=8,
                                     image_size=cfg.image_size, seed=k, task=name)
            cls.dirs[name] = d

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_train_steps_keep_convs_frozen(self):
        torch.manual_seed(0)
        from omniadapt import OmniAdaptPolicy
        init = OmniAdaptPolicy(tiny_config(task_names=["pick", "pour"]))
        model, losses = train(tiny_config(), self.dirs, steps=4, batch_size=2, lr=1e-3,
                              log=lambda *_: None)
        self.assertEqual(len(losses), 4)
        self.assertTrue(all(torch.isfinite(torch.tensor(losses))))
        self.assertEqual(model.cfg.task_names, ["pick", "pour"])
        # same seed -> same initial convs; training must not have touched them
        for a, b in zip(init.backbone.conv_parameters(), model.backbone.conv_parameters()):
            torch.testing.assert_close(a, b, atol=0, rtol=0)
            self.assertFalse(b.requires_grad)
        for d in dabn_modules(model):  # both tasks saw batches
            self.assertEqual(d.num_batches_tracked.tolist(), [2, 2])
        moved = any(not torch.equal(a, b) for a, b in
                    zip(init.backbone.bn1.route.parameters(), model.backbone.bn1.route.parameters()))
        self.assertTrue(moved, "routing MLP did not train")
        self.assertFalse(torch.equal(init.decoder.head.weight, model.decoder.head.weight))
        # checkpoint round trip
        path = os.path.join(self.tmp.name, "ckpt.pt")
        save_checkpoint(model, path)
        again = load_checkpoint(path)
        images, qpos = _support.random_inputs(model.cfg)
        with torch.no_grad():
            torch.testing.assert_close(again(images, qpos, task=1), model(images, qpos, task=1))

    def test_cli(self):
        out = os.path.join(self.tmp.name, "cli.pt")
        rc = train_main(["--task", f"pick={self.dirs['pick']}", "--config", "tiny",
                         "--variant", "hit", "--steps", "2", "--batch-size", "2", "--out", out])
        self.assertEqual(rc, 0)
        self.assertEqual(load_checkpoint(out).cfg.variant, "hit")


if __name__ == "__main__":
    unittest.main()
