"""PyTorch against the runtime in one process: the reference policy (converters/torch) built
at a fresh seed, exported, converted with omni-convert, loaded with omni.Session; every task,
an unseen task embedding and adapt-mode runs compared with the model's own outputs, both
decoders. Skipped without Debian's python3-torch."""

import os
import subprocess
import sys
import unittest

import numpy as np

from _support import BIN, ROOT, omni, scratch_dir

sys.path.insert(0, os.path.join(ROOT, "converters", "torch"))
try:
    import torch

    from omniadapt.export import export_onnx
    from omniadapt.golden import golden_inputs, reference_model
except ImportError:  # reported as a skip
    torch = None

SEED = 2026


def within_bound(ours, expected):
    return float(np.max(np.abs(ours - expected))) <= 1e-4 * max(1.0, float(np.max(np.abs(expected))))


@unittest.skipIf(torch is None, "no PyTorch (Debian's python3-torch)")
class TorchParityTest(unittest.TestCase):
    def test_the_runtime_computes_what_pytorch_does(self):
        torch.set_num_threads(1)
        work = scratch_dir(self)
        for variant in ("act", "hit"):
            with self.subTest(variant=variant):
                model = reference_model(variant, seed=SEED)
                cfg = model.cfg
                onnx_path, omni_path = os.path.join(work, f"{variant}.onnx"), os.path.join(work, f"{variant}.omni")
                export_onnx(model, onnx_path, spatial_attention=True)
                subprocess.run([os.path.join(BIN, "omni-convert"), onnx_path, "-o", omni_path], check=True,
                               stdout=subprocess.DEVNULL)
                images, qpos, adapt_images, unseen = golden_inputs(cfg, seed=SEED)
                feeds = {"images": images.numpy(), "qpos": qpos.numpy()}
                session = omni.Session(omni_path, threads=2)
                with torch.no_grad():
                    for k, task in enumerate(cfg.task_names):
                        actions, attention = model(images, qpos, task=k, return_attention=True)
                        session.set_task(task)
                        out = session.run(feeds)
                        self.assertTrue(within_bound(out["actions"], actions.numpy()), f"{task} actions")
                        self.assertTrue(within_bound(out["spatial_attention"], attention.numpy()), f"{task} attention")
                    session.set_task(cfg.task_names[0])
                    session.set_task_embedding(unseen.numpy())
                    self.assertTrue(within_bound(session.run(feeds)["actions"],
                                                 model(images, qpos, task=0, embedding=unseen).numpy()), "unseen")

                    fresh = omni.Session(omni_path)
                    fresh.set_task(cfg.task_names[0])
                    fresh.set_dabn_mode("adapt")
                    model.set_dabn_mode("adapt")
                    for s in range(adapt_images.shape[0]):
                        expected = model(adapt_images[s], qpos, task=0).numpy()
                        ours = fresh.run({"images": adapt_images[s].numpy(), "qpos": feeds["qpos"]})["actions"]
                        self.assertTrue(within_bound(ours, expected), f"adapt run {s}")
                    model.set_dabn_mode("freeze")
                    fresh.set_dabn_mode("freeze")
                    self.assertTrue(within_bound(fresh.run(feeds)["actions"], model(images, qpos, task=0).numpy()),
                                    "after adapt")


if __name__ == "__main__":
    unittest.main()
