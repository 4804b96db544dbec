import math
import unittest

import _support  # noqa: F401
import torch

from omniadapt.loss import chunk_loss


class LossTest(unittest.TestCase):
    def test_hand_computed(self):
        # T = 3, D = 2, one sample
        pred = torch.tensor([[[3.0, 4.0], [3.0, 4.0], [0.0, 0.0]]])
        target = torch.tensor([[[0.0, 0.0], [3.0, 0.0], [0.0, 1.0]]])
        # accuracy norms: 5, 4, 1; smoothness norms: (k=1) 0, 0, 5
        expected = 0.95 ** 2 * (5 + 0) + 0.95 ** 1 * (4 + 0) + 1.0 * (1 + 0.2 * 5)
        self.assertAlmostEqual(float(chunk_loss(pred, target)), expected, places=5)

    def test_padding_and_batch_mean(self):
        pred = torch.tensor([[[3.0, 4.0], [3.0, 4.0], [0.0, 0.0]]])
        target = torch.tensor([[[0.0, 0.0], [3.0, 0.0], [0.0, 1.0]]])
        is_pad = torch.tensor([[False, False, True]])
        single = 0.95 ** 2 * 5 + 0.95 * 4
        self.assertAlmostEqual(float(chunk_loss(pred, target, is_pad)), single, places=5)
        pred2 = torch.cat([pred, torch.zeros_like(pred)])
        target2 = torch.cat([target, torch.zeros_like(target)])
        pad2 = torch.cat([is_pad, torch.zeros_like(is_pad)])
        self.assertAlmostEqual(float(chunk_loss(pred2, target2, pad2)), single / 2, places=5)

    def test_gradient_finite_at_zero_error(self):
        pred = torch.zeros(2, 4, 13, requires_grad=True)
        chunk_loss(pred, torch.zeros(2, 4, 13)).backward()
        self.assertTrue(torch.isfinite(pred.grad).all())
        self.assertTrue(math.isfinite(float(chunk_loss(pred, torch.ones(2, 4, 13)))))


if __name__ == "__main__":
    unittest.main()
