"""The paper's ablations and baselines as PolicyConfig switches: which CBAM gates, DABN or
ACT's frozen BatchNorm, ACT's CVAE style encoder and L1 loss; each trains, exports and the
ONNX graph reproduces torch (numpy evaluator)."""

import os
import tempfile
import unittest

import numpy as np
import torch

import _support  # noqa: F401  (import path)
from omniadapt.config import tiny_config
from omniadapt.dabn import dabn_modules
from omniadapt.export import export_onnx
from omniadapt.loss import l1_loss
from omniadapt.model import OmniAdaptPolicy
from omniadapt.onnx_numpy import OnnxNumpy


def model_for(**over):
    torch.manual_seed(0)
    return OmniAdaptPolicy(tiny_config(task_names=["t"], **over))


class AblationTest(unittest.TestCase):
    def test_attention_gates(self):
        images, qpos = _support.random_inputs(tiny_config())
        for attention, has_map in (("cbam", True), ("channel", False), ("spatial", True), ("none", False)):
            with self.subTest(attention=attention), torch.no_grad():
                m = model_for(attention=attention).eval()
                actions, att = m(images, qpos, return_attention=True)
                self.assertEqual(tuple(actions.shape), (1, 4, 13))
                self.assertEqual(att is not None, has_map)
                self.assertEqual(m.cbam.mlp is not None, attention in ("cbam", "channel"))

    def test_frozen_norm_never_moves_and_trains_nothing_in_the_backbone(self):
        m = model_for(norm="frozen").train()
        before = [d.running_mean.clone() for d in dabn_modules(m)]
        images, qpos = _support.random_inputs(m.cfg, batch=2)
        m(images, qpos).sum().backward()
        for b, d in zip(before, dabn_modules(m)):
            self.assertTrue(torch.equal(b, d.running_mean))
        trainable = {id(p) for p in m.trainable_parameters()}
        self.assertFalse(any(id(p) in trainable for p in m.backbone.parameters()))
        # DABN, by contrast, moves its statistics in training.
        d = model_for().train()
        d(images, qpos)
        self.assertFalse(torch.equal(dabn_modules(d)[0].running_mean, torch.zeros_like(before[0])))

    def test_cvae_encodes_in_training_and_uses_z_zero_otherwise(self):
        m = model_for(cvae=True)
        images, qpos = _support.random_inputs(m.cfg, batch=2)
        target = torch.randn(2, 4, 13)
        is_pad = torch.tensor([[False, False, True, True], [False] * 4])
        pred, kl = m.train()(images, qpos, normalized=True, target=target, is_pad=is_pad)
        self.assertEqual(tuple(pred.shape), (2, 4, 13))
        self.assertGreaterEqual(float(kl), 0.0)
        (l1_loss(pred, target, is_pad) + 10 * kl).backward()
        self.assertIsNotNone(m.style.to_latent.weight.grad)
        with torch.no_grad():
            a = m.eval()(images, qpos)
            b = m(images, qpos)
        self.assertTrue(torch.equal(a, b), "inference is deterministic (z = 0)")

    def test_l1_loss_ignores_padded_steps(self):
        pred, target = torch.zeros(1, 2, 3), torch.ones(1, 2, 3)
        self.assertAlmostEqual(float(l1_loss(pred, target)), 1.0)
        self.assertAlmostEqual(float(l1_loss(pred, target, torch.tensor([[False, True]]))), 0.5)

    def test_every_row_exports_and_the_onnx_matches_torch(self):
        images, qpos = _support.random_inputs(tiny_config(), seed=3)
        rows = {"act_baseline": dict(cvae=True, loss="l1", norm="frozen", attention="none"),
                "hit_baseline": dict(variant="hit", norm="frozen", attention="none"),
                "no_sam": dict(attention="channel"), "no_cam": dict(attention="spatial")}
        with tempfile.TemporaryDirectory() as tmp:
            for name, over in rows.items():
                with self.subTest(row=name), torch.no_grad():
                    m = model_for(**over).eval()
                    path = os.path.join(tmp, name + ".onnx")
                    export_onnx(m, path)
                    out = OnnxNumpy(path).run({"images": images.numpy(), "qpos": qpos.numpy(),
                                               "task": np.array([0], dtype=np.int64)})
                    ref = m(images, qpos).numpy()
                    self.assertLess(np.abs(out["actions"] - ref).max(), 1e-4 * max(1.0, np.abs(ref).max()))
            with self.assertRaises(ValueError):
                export_onnx(model_for(attention="none"), os.path.join(tmp, "x.onnx"), spatial_attention=True)


if __name__ == "__main__":
    unittest.main()
