"""Shared test setup: import path, 2 threads, small helpers."""

import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "converters", "torch"))

import torch  # noqa: E402

torch.set_num_threads(2)

GOLDEN_DIR = os.path.join(ROOT, "tests", "golden", "omniadapt_tiny")


def random_inputs(cfg, batch=1, seed=0):
    g = torch.Generator().manual_seed(seed)
    h, w = cfg.image_size
    images = torch.randint(0, 256, (batch, cfg.num_views, 3, h, w), generator=g, dtype=torch.uint8)
    return images, torch.randn(batch, cfg.state_dim, generator=g)
