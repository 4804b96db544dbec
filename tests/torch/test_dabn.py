import unittest

import _support  # noqa: F401
import torch
from torch import nn

from omniadapt.dabn import DABN, plain_batchnorm


def make_dabn(c=6, k=3):
    torch.manual_seed(0)
    d = DABN(c, k, embedding_dim=64, hidden_dim=8, eps=1e-5, momentum=0.1)
    with torch.no_grad():
        d.route.fc2.weight.normal_(0, 0.3)
    return d, torch.randn(k, 64)


class DabnTest(unittest.TestCase):
    def test_routing_starts_at_identity_affine(self):
        d = DABN(5, 2)
        gamma, beta = d.affine(torch.randn(64))
        torch.testing.assert_close(gamma, torch.ones(5))
        torch.testing.assert_close(beta, torch.zeros(5))

    def test_train_update_matches_batchnorm2d(self):
        d, emb = make_dabn()
        bn = nn.BatchNorm2d(6, eps=1e-5, momentum=0.1).train()
        task = 1
        with torch.no_grad():
            gamma, beta = d.affine(emb[task])
            bn.weight.copy_(gamma)
            bn.bias.copy_(beta)
        d.train()
        untouched = d.running_mean[[0, 2]].clone(), d.running_var[[0, 2]].clone()
        g = torch.Generator().manual_seed(1)
        for step in range(4):
            x = torch.randn(3, 6, 5, 7, generator=g) * (step + 1) + step
            d.bind(task, emb[task])
            y = d(x)
            y_ref = bn(x)
            torch.testing.assert_close(y, y_ref, atol=1e-5, rtol=1e-5)
        torch.testing.assert_close(d.running_mean[task], bn.running_mean, atol=1e-6, rtol=1e-6)
        torch.testing.assert_close(d.running_var[task], bn.running_var, atol=1e-6, rtol=1e-6)
        self.assertEqual(int(d.num_batches_tracked[task]), int(bn.num_batches_tracked))
        torch.testing.assert_close(d.running_mean[[0, 2]], untouched[0], atol=0, rtol=0)
        torch.testing.assert_close(d.running_var[[0, 2]], untouched[1], atol=0, rtol=0)

    def test_adapt_mode_is_train_mode_bn_in_eval(self):
        d, emb = make_dabn()
        d.eval()
        d.adapt = True
        bn = plain_batchnorm(d, 2, emb[2]).train()
        x = torch.randn(2, 6, 4, 4)
        d.bind(2, emb[2])
        torch.testing.assert_close(d(x), bn(x), atol=1e-5, rtol=1e-5)
        torch.testing.assert_close(d.running_var[2], bn.running_var, atol=1e-6, rtol=1e-6)

    def test_eval_uses_task_stats_and_equals_plain_bn(self):
        d, emb = make_dabn()
        with torch.no_grad():
            d.running_mean.normal_()
            d.running_var.uniform_(0.5, 2.0)
        d.eval()
        x = torch.randn(2, 6, 4, 3)
        outs = []
        for k in range(3):
            d.bind(k, emb[k])
            y = d(x)
            torch.testing.assert_close(y, plain_batchnorm(d, k, emb[k]).eval()(x), atol=0, rtol=0)
            mean, var = d.running_mean[k].reshape(1, -1, 1, 1), d.running_var[k].reshape(1, -1, 1, 1)
            gamma, beta = (t.reshape(1, -1, 1, 1) for t in d.affine(emb[k]))
            # sqrt(var + eps), not the paper's sigma^2 + eps
            torch.testing.assert_close(y, (x - mean) / torch.sqrt(var + 1e-5) * gamma + beta)
            outs.append(y)
        self.assertFalse(torch.allclose(outs[0], outs[1]))

    def test_errors(self):
        d, emb = make_dabn()
        d.train()
        d.bind(0, emb[0])
        with self.assertRaises(ValueError):
            d(torch.randn(1, 6, 1, 1))
        d.bind(3, emb[0])
        with self.assertRaises(IndexError):
            d(torch.randn(2, 6, 2, 2))


if __name__ == "__main__":
    unittest.main()
