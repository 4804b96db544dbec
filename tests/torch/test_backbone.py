import os
import tempfile
import unittest

import _support  # noqa: F401
import torch
import torchvision
from torch import nn

from omniadapt import tiny_config
from omniadapt.backbone import ResNet18Backbone, load_torchvision_resnet18
from omniadapt.dabn import DABN, dabn_modules
from omniadapt.synthetic import write_synthetic_episodes
from omniadapt.train import train


class BackboneTest(unittest.TestCase):
    def test_convs_frozen_and_dabn_everywhere(self):
        b = ResNet18Backbone(num_tasks=2, width=8)
        convs = [m for m in b.modules() if isinstance(m, nn.Conv2d)]
        self.assertEqual(len(convs), 20)
        self.assertTrue(all(not m.weight.requires_grad for m in convs))
        self.assertEqual(len(dabn_modules(b)), 20)
        self.assertFalse(any(isinstance(m, nn.BatchNorm2d) for m in b.modules()))
        trainable = [n for n, p in b.named_parameters() if p.requires_grad]
        self.assertTrue(all(".route." in n or n == "task_embeddings" for n in trainable))

    def test_torchvision_structure_and_weights(self):
        torch.manual_seed(0)
        tv = torchvision.models.resnet18(weights=None).eval()
        with torch.no_grad():
            for m in tv.modules():
                if isinstance(m, nn.BatchNorm2d):
                    m.weight.uniform_(0.5, 1.5)
                    m.bias.normal_(0, 0.1)
                    m.running_mean.normal_(0, 0.1)
                    m.running_var.uniform_(0.5, 2.0)
        ours = ResNet18Backbone(num_tasks=2, width=64)
        tv_convs = {n for n, m in tv.named_modules() if isinstance(m, nn.Conv2d)}
        our_convs = {n for n, m in ours.named_modules() if isinstance(m, nn.Conv2d)}
        self.assertEqual(tv_convs, our_convs)
        tv_bns = {n for n, m in tv.named_modules() if isinstance(m, nn.BatchNorm2d)}
        self.assertEqual(tv_bns, {n for n, m in ours.named_modules() if isinstance(m, DABN)})
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "resnet18.pth")
            torch.save(tv.state_dict(), path)
            load_torchvision_resnet18(ours, path)
        self.assertTrue(all(not p.requires_grad for p in ours.conv_parameters()))
        features = nn.Sequential(*list(tv.children())[:-2])
        x = torch.randn(2, 3, 64, 80)
        ours.eval()
        with torch.no_grad():
            ref = features(x)
            for k in range(2):
                torch.testing.assert_close(ours(x, k), ref, atol=1e-4, rtol=1e-4)

    def test_train_loads_pretrained_and_keeps_it_frozen(self):
        torch.manual_seed(1)
        state = torchvision.models.resnet18(weights=None).state_dict()
        cfg = tiny_config(backbone_width=64)  # torchvision's widths, tiny everything else
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "resnet18.pth")
            torch.save(state, path)
            write_synthetic_episodes(os.path.join(d, "pick"), cfg.camera_names,
                                     num_episodes=1, length=4, image_size=cfg.image_size)
            model, history = train(cfg, {"pick": os.path.join(d, "pick")}, steps=2,
                                   batch_size=2, pretrained=path, log=lambda *_: None)
        self.assertEqual(history["steps"], 2)
        convs = {n: m for n, m in model.backbone.named_modules() if isinstance(m, nn.Conv2d)}
        self.assertEqual(len(convs), 20)
        for name, conv in convs.items():
            self.assertFalse(conv.weight.requires_grad)
            torch.testing.assert_close(conv.weight, state[name + ".weight"], atol=0, rtol=0)


if __name__ == "__main__":
    unittest.main()
