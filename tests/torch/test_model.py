import unittest

import _support
import torch

from omniadapt import OmniAdaptPolicy, tiny_config
from omniadapt.dabn import replace_dabn_with_batchnorm
from omniadapt.golden import reference_model
from omniadapt.position import sine_position_embedding


class ModelTest(unittest.TestCase):
    def test_shapes_both_variants(self):
        for variant in ("act", "hit"):
            with self.subTest(variant=variant):
                cfg = tiny_config(variant=variant, image_size=(64, 72))
                torch.manual_seed(0)
                model = OmniAdaptPolicy(cfg).eval()
                images, qpos = _support.random_inputs(cfg, batch=2)
                with torch.no_grad():
                    actions, att = model(images, qpos, task=1, return_attention=True)
                self.assertEqual(tuple(actions.shape), (2, cfg.chunk_size, 13))
                self.assertEqual(tuple(att.shape), (2, cfg.num_views) + cfg.feature_size)
                self.assertEqual(cfg.feature_size, (2, 3))
                self.assertTrue(((att > 0) & (att < 1)).all())

    def test_full_config_feature_size(self):
        from omniadapt import full_config
        cfg = full_config()
        self.assertEqual(cfg.feature_size, (8, 10))
        self.assertEqual((cfg.d_model, cfg.chunk_size, cfg.num_views), (512, 50, 3))

    def test_tasks_and_normalization(self):
        model = reference_model("act")
        images, qpos = _support.random_inputs(model.cfg)
        with torch.no_grad():
            a0 = model(images, qpos, task=0)
            model.set_task("task_b")
            a1 = model(images, qpos)
            n1 = model(images, qpos, normalized=True)
        self.assertFalse(torch.allclose(a0, a1))
        torch.testing.assert_close(a1, n1 * model.action_std + model.action_mean)

    def test_plain_bn_path_matches_dabn(self):
        model = reference_model("hit")
        images, qpos = _support.random_inputs(model.cfg)
        for k in range(2):
            plain = OmniAdaptPolicy(model.cfg)
            plain.load_state_dict(model.state_dict())
            emb = model.backbone.task_embeddings[k].detach()
            plain.backbone = replace_dabn_with_batchnorm(model.backbone, k, emb)
            plain.eval()
            with torch.no_grad():
                torch.testing.assert_close(plain(images, qpos), model(images, qpos, task=k),
                                           atol=0, rtol=0)

    def test_unseen_embedding_equals_trained_one(self):
        model = reference_model("act")
        images, qpos = _support.random_inputs(model.cfg)
        with torch.no_grad():
            ref = model(images, qpos, task=1)
            got = model(images, qpos, task=1, embedding=model.backbone.task_embeddings[1])
        torch.testing.assert_close(got, ref, atol=0, rtol=0)

    def test_sine_embedding(self):
        pos = sine_position_embedding(8, 2, 3)
        self.assertEqual(tuple(pos.shape), (8, 2, 3))
        # channel 0: sin of the normalized y coordinate, channel 4: sin of x
        self.assertAlmostEqual(float(pos[0, 1, 0]), float(torch.sin(torch.tensor(2 / (2 + 1e-6) * 6.283185307))), places=5)
        self.assertAlmostEqual(float(pos[5, 0, 2]), float(torch.cos(torch.tensor(3 / (3 + 1e-6) * 6.283185307))), places=5)


if __name__ == "__main__":
    unittest.main()
