import contextlib
import io
import os
import re
import tempfile
import unittest
from unittest import mock

import _support
import torch

from omniadapt import tiny_config
from omniadapt import train as train_module
from omniadapt.checkpoint import load_checkpoint, save_checkpoint
from omniadapt.dabn import dabn_modules
from omniadapt.synthetic import write_synthetic_episodes
from omniadapt.train import load_task, main as train_main, train

PROGRESS = re.compile(r"step \d+/\d+  loss \d+\.\d{4}(  held-out \d+\.\d{4})?"
                      r"  \d+\.\d steps/s  \d+\.\d s elapsed")


def quiet(*_):
    pass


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
        # 4 episodes: the default holds the last one out
        cls.four = os.path.join(cls.tmp.name, "four")
        write_synthetic_episodes(cls.four, cfg.camera_names, num_episodes=4, length=6,
                                 image_size=cfg.image_size, seed=2, task="four")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_train_steps_keep_convs_frozen(self):
        torch.manual_seed(0)
        from omniadapt import OmniAdaptPolicy
        init = OmniAdaptPolicy(tiny_config(task_names=["pick", "pour"]))
        model, history = train(tiny_config(), self.dirs, steps=4, batch_size=2, lr=1e-3, log=quiet)
        losses = history["losses"]
        self.assertEqual(len(losses), 4)
        self.assertTrue(all(torch.isfinite(torch.tensor(losses))))
        self.assertEqual(history["val_losses"], [])  # 2 episodes per task: nothing held out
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

    def test_held_out_episodes_are_never_trained_on(self):
        sampled, batches = [], train_module.batches

        def recording(tasks, batch_size, rng):
            for task, indices in batches(tasks, batch_size, rng):
                sampled.append((task, indices))
                yield task, indices

        with mock.patch.object(train_module, "batches", recording):
            model, history = train(tiny_config(), {"four": self.four}, steps=6, batch_size=4,
                                   val_every=4, log=quiet)
        task = sampled[0][0]
        self.assertEqual(task.num_train, 3)
        trained = {int(task.data.episode[i]) for _, indices in sampled for i in indices}
        self.assertTrue(trained <= {0, 1, 2}, trained)
        self.assertEqual(set(task.data.episode[task.held_out].tolist()), {3})
        self.assertEqual(len(task.held_out), 6)  # every timestep of the held-out episode
        self.assertEqual([s for s, _ in history["val_losses"]], [4, 6])  # every 4 and at the end
        self.assertFalse(model.training)

    def test_val_episodes_option(self):
        cfg = tiny_config()
        self.assertEqual(load_task(0, "pick", self.dirs["pick"], cfg).num_train, 2)
        self.assertEqual(load_task(0, "four", self.four, cfg, val_episodes=2).num_train, 2)
        with self.assertRaises(ValueError):
            load_task(0, "four", self.four, cfg, val_episodes=4)

    def test_time_budget_progress_and_summary(self):
        lines = []
        _, history = train(tiny_config(), {"four": self.four}, steps=10**6, batch_size=2,
                           val_every=3, time_budget=0.5, progress_every=0.1, log=lines.append)
        self.assertLess(history["steps"], 10**6)
        self.assertGreaterEqual(history["train_seconds"], 0.5)
        progress = [line for line in lines if line.startswith("step ")]
        self.assertTrue(progress, lines)
        for line in progress:
            self.assertRegex(line, PROGRESS)
        summary = lines[-1]
        self.assertIn("--time-budget 0.5 s reached", summary)
        self.assertIn(f"done: {history['steps']} steps", summary)
        self.assertRegex(summary, r"held-out \d+\.\d{4}$")

    def test_same_seed_same_losses(self):
        def losses(seed):
            return train(tiny_config(), self.dirs, steps=3, batch_size=2, seed=seed,
                         log=quiet)[1]["losses"]
        self.assertEqual(losses(1), losses(1))
        self.assertNotEqual(losses(1), losses(2))

    def test_cli(self):
        out = os.path.join(self.tmp.name, "cli.pt")
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            rc = train_main(["--task", f"pick={self.dirs['pick']}", "--task", f"four={self.four}",
                             "--config", "tiny", "--variant", "hit", "--steps", "2",
                             "--batch-size", "2", "--augment", "none", "--lr-schedule",
                             "constant", "--verbose", "--out", out])
        self.assertEqual(rc, 0)
        self.assertEqual(len(PROGRESS.findall(err.getvalue())), 2)  # --verbose: every step
        self.assertIn("done: 2 steps", err.getvalue())
        self.assertEqual(load_checkpoint(out).cfg.variant, "hit")
        extra = torch.load(out)["extra"]
        self.assertEqual(extra["steps"], 2)
        self.assertEqual(len(extra["losses"]), 2)
        self.assertEqual([s for s, _ in extra["val_losses"]], [2])
        self.assertGreater(extra["train_seconds"], 0)

    def test_cli_bad_usage(self):
        for args in (["--steps", "0"], ["--image-size", "big"], ["--augment", "flip"]):
            with self.assertRaises(SystemExit) as e, contextlib.redirect_stderr(io.StringIO()):
                train_main(["--task", "a=b", "--out", "x.pt"] + args)
            self.assertEqual(e.exception.code, 2)


if __name__ == "__main__":
    unittest.main()
