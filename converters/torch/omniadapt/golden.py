"""Golden vectors for the runtime's parity test (tiny config, both variants).

The model is seeded and given distinct per-task state without training: each task's
running statistics come from train-mode backbone passes over its own synthetic
images, the routing MLPs' output layers and the normalization stats are randomized.
Everything is written under OUT (default tests/golden/omniadapt_tiny):

  {variant}.onnx                          exported with the spatial_attention output
  images.npy u8 [1,N,3,H,W], qpos.npy f32 [1,13], task_{k}.npy i64 [1]
  {variant}_task{k}_actions.npy           f32 [1,T,13]  (freeze mode, task k)
  {variant}_task{k}_spatial_attention.npy f32 [1,N,h,w]
  adapt_images.npy u8 [S,1,N,3,H,W]       S consecutive adapt-mode runs (task 0)
  {variant}_adapt_actions.npy             f32 [S,1,T,13] output of each adapt run
  {variant}_after_adapt_actions.npy       f32 [1,T,13] freeze-mode run on images.npy after them
  unseen_embedding.npy f32 [E]            routed for every DABN, task 0's running stats
  {variant}_unseen_actions.npy            f32 [1,T,13]
  manifest.json                           shapes, semantics, tolerance

  python3 -m omniadapt.golden [--out DIR]
"""

import argparse
import json
import os
import sys

import numpy as np
import torch

from .config import tiny_config
from .dabn import DABN_ONNX_CONTRACT, dabn_modules
from .export import export_onnx
from .model import OmniAdaptPolicy

SEED = 1234
ADAPT_STEPS = 3
TOLERANCE = "max abs error <= 1e-4 * max(1, max |expected|)"


def reference_model(variant: str, seed: int = SEED, **overrides) -> OmniAdaptPolicy:
    """A seeded tiny model with distinct, non-trivial state for every task."""
    cfg = tiny_config(variant=variant, **overrides)
    torch.manual_seed(seed)
    model = OmniAdaptPolicy(cfg)
    g = torch.Generator().manual_seed(seed + 1)
    h, w = cfg.image_size
    with torch.no_grad():
        model.cbam.spatial.weight.normal_(0.0, 0.5, generator=g)
        for d in dabn_modules(model):
            d.route.fc2.weight.normal_(0.0, 0.2, generator=g)
            d.route.fc2.bias.add_(torch.randn(d.route.fc2.bias.shape, generator=g) * 0.1)
        model.backbone.train()
        for k in range(cfg.num_tasks):
            for _ in range(3):
                imgs = torch.randint(0, 256, (2 * cfg.num_views, 3, h, w), generator=g)
                x = (imgs.float() / 255.0 * (0.5 + 0.5 * k) - model.image_mean) / model.image_std
                model.backbone(x, k)
        model.set_normalization(
            torch.rand(cfg.state_dim, generator=g) * 2 - 1,
            torch.rand(cfg.state_dim, generator=g) + 0.5,
            torch.rand(cfg.action_dim, generator=g) * 2 - 1,
            torch.rand(cfg.action_dim, generator=g) + 0.5)
    return model.eval()


def golden_inputs(cfg, seed: int = SEED):
    g = torch.Generator().manual_seed(seed + 2)
    h, w = cfg.image_size
    n = cfg.num_views
    images = torch.randint(0, 256, (1, n, 3, h, w), generator=g, dtype=torch.uint8)
    qpos = torch.randn(1, cfg.state_dim, generator=g)
    adapt_images = torch.randint(0, 256, (ADAPT_STEPS, 1, n, 3, h, w), generator=g, dtype=torch.uint8)
    unseen = torch.randn(cfg.embedding_dim, generator=g)
    return images, qpos, adapt_images, unseen


def _save(out, name, array, manifest):
    array = np.ascontiguousarray(array)
    np.save(os.path.join(out, name), array)
    manifest["files"][name] = {"dtype": str(array.dtype), "shape": list(array.shape)}


def generate(out: str) -> dict:
    torch.set_num_threads(2)
    os.makedirs(out, exist_ok=True)
    manifest = {"files": {}, "tolerance": TOLERANCE, "seed": SEED,
                "regenerate": "cd converters/torch && /usr/bin/python3 -m omniadapt.golden",
                "dabn_contract": DABN_ONNX_CONTRACT, "variants": {}}
    for variant in ("act", "hit"):
        model = reference_model(variant)
        cfg = model.cfg
        images, qpos, adapt_images, unseen = golden_inputs(cfg)
        onnx_name = f"{variant}.onnx"
        export_onnx(model, os.path.join(out, onnx_name), spatial_attention=True)
        manifest["variants"][variant] = {"onnx": onnx_name, "config": cfg.to_dict(),
                                         "task_names": cfg.task_names}
        if variant == "act":
            _save(out, "images.npy", images.numpy(), manifest)
            _save(out, "qpos.npy", qpos.numpy(), manifest)
            _save(out, "adapt_images.npy", adapt_images.numpy(), manifest)
            _save(out, "unseen_embedding.npy", unseen.numpy(), manifest)
            for k in range(cfg.num_tasks):
                _save(out, f"task_{k}.npy", np.array([k], dtype=np.int64), manifest)
        with torch.no_grad():
            for k in range(cfg.num_tasks):
                a, att = model(images, qpos, task=k, return_attention=True)
                _save(out, f"{variant}_task{k}_actions.npy", a.numpy(), manifest)
                _save(out, f"{variant}_task{k}_spatial_attention.npy", att.numpy(), manifest)
            a = model(images, qpos, task=0, embedding=unseen)
            _save(out, f"{variant}_unseen_actions.npy", a.numpy(), manifest)
            model.set_dabn_mode("adapt")
            seq = np.stack([model(adapt_images[s], qpos, task=0).numpy() for s in range(ADAPT_STEPS)])
            model.set_dabn_mode("freeze")
            _save(out, f"{variant}_adapt_actions.npy", seq, manifest)
            _save(out, f"{variant}_after_adapt_actions.npy", model(images, qpos, task=0).numpy(), manifest)
    manifest["semantics"] = {
        "taskK": "freeze mode, graph input task = [K], inputs images.npy and qpos.npy",
        "unseen": "task 0's running statistics, gamma/beta from the DABN routing MLP "
                  "(route_w1/b1/w2/b2 inputs) applied to unseen_embedding.npy",
        "adapt": f"fresh model, task 0, {ADAPT_STEPS} runs in adapt mode on adapt_images[s] "
                 "with qpos.npy: each DABN normalizes with the run's batch statistics and "
                 "updates task 0's running stats (momentum attribute, unbiased variance); "
                 "after_adapt = a freeze-mode run on images.npy with the adapted stats",
    }
    with open(os.path.join(out, "manifest.json"), "w") as f:
        json.dump(manifest, f, indent=1, sort_keys=True)
        f.write("\n")
    return manifest


def default_out() -> str:
    here = os.path.dirname(os.path.abspath(__file__))
    return os.path.normpath(os.path.join(here, "..", "..", "..", "tests", "golden", "omniadapt_tiny"))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=default_out())
    args = ap.parse_args(argv)
    manifest = generate(args.out)
    total = sum(os.path.getsize(os.path.join(args.out, f)) for f in os.listdir(args.out))
    print(f"wrote {len(manifest['files']) + 3} files to {args.out} ({total} bytes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
