"""Offline training over ACT-layout episodes, one data directory per task.

Trains the DABN routing MLPs and task embeddings, CBAM, projection, proprio MLP and
transformer; the backbone convs stay frozen (asserted before and after). Batches
are single-task, tasks taken round-robin. The loss (loss.py) is on normalized actions.

  python3 -m omniadapt.train --task pick=DIR [--task pour=DIR2] --config tiny \
      --steps 20 --out ckpt.pt
"""

import argparse
import itertools
import sys

import torch
from torch.utils.data import DataLoader, RandomSampler

from .backbone import load_torchvision_resnet18
from .checkpoint import save_checkpoint
from .config import full_config, tiny_config
from .data import EpisodeDataset, episode_paths, normalization_stats
from .loss import chunk_loss
from .model import OmniAdaptPolicy


def assert_convs_frozen(model: OmniAdaptPolicy) -> None:
    convs = model.backbone.conv_parameters()
    if any(p.requires_grad for p in convs):
        raise AssertionError("backbone conv weights must be frozen")
    trainable = {id(p) for p in model.trainable_parameters()}
    if any(id(p) in trainable for p in convs):
        raise AssertionError("a backbone conv weight is in the optimizer")


def train(cfg, task_dirs, steps: int, batch_size: int = 4, lr: float = 1e-4,
          weight_decay: float = 1e-4, seed: int = 0, pretrained: str = None, log=print):
    """task_dirs: {task name: episode directory}; pretrained: optional local torchvision
    resnet18 state dict (.pth, needs backbone_width 64). Returns (model, losses)."""
    torch.manual_seed(seed)
    cfg.task_names = list(task_dirs)
    model = OmniAdaptPolicy(cfg)
    if pretrained:
        load_torchvision_resnet18(model.backbone, pretrained)
    paths = {name: episode_paths(d) for name, d in task_dirs.items()}
    stats = normalization_stats([p for ps in paths.values() for p in ps])
    model.set_normalization(**stats)
    loaders = []
    for k, name in enumerate(cfg.task_names):
        ds = EpisodeDataset(paths[name], cfg.camera_names, cfg.chunk_size, task_index=k)
        gen = torch.Generator().manual_seed(seed + k)
        sampler = RandomSampler(ds, replacement=True, num_samples=10**9, generator=gen)
        loaders.append(iter(DataLoader(ds, batch_size=batch_size, sampler=sampler)))

    assert_convs_frozen(model)
    conv_before = [p.detach().clone() for p in model.backbone.conv_parameters()]
    params = model.trainable_parameters()
    opt = torch.optim.AdamW(params, lr=lr, weight_decay=weight_decay)
    a_mean, a_std = model.action_mean, model.action_std
    model.train()
    losses = []
    for step, k in zip(range(steps), itertools.cycle(range(cfg.num_tasks))):
        batch = next(loaders[k])
        pred = model(batch["images"], batch["qpos"], task=k, normalized=True)
        target = (batch["actions"] - a_mean) / a_std
        loss = chunk_loss(pred, target, batch["is_pad"])
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        losses.append(float(loss))
        log(f"step {step} task {cfg.task_names[k]} loss {losses[-1]:.4f}")
    assert_convs_frozen(model)
    for before, p in zip(conv_before, model.backbone.conv_parameters()):
        if not torch.equal(before, p):
            raise AssertionError("a backbone conv weight changed during training")
    return model.eval(), losses


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", action="append", required=True, metavar="NAME=DIR")
    ap.add_argument("--config", choices=["tiny", "full"], default="tiny")
    ap.add_argument("--variant", choices=["act", "hit"], default="act")
    ap.add_argument("--cameras", default=None, help="comma-separated camera names")
    ap.add_argument("--image-size", default=None, help="HxW, e.g. 240x320")
    ap.add_argument("--chunk-size", type=int, default=None)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--batch-size", type=int, default=4)
    ap.add_argument("--lr", type=float, default=1e-4)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--pretrained", default=None, help="local torchvision resnet18 .pth")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    task_dirs = {}
    for spec in args.task:
        name, sep, d = spec.partition("=")
        if not sep or not name or not d:
            ap.error(f"--task expects NAME=DIR, got {spec!r}")
        task_dirs[name] = d
    over = {"variant": args.variant}
    if args.cameras:
        over["camera_names"] = args.cameras.split(",")
    if args.image_size:
        over["image_size"] = tuple(int(v) for v in args.image_size.lower().split("x"))
    if args.chunk_size:
        over["chunk_size"] = args.chunk_size
    cfg = (tiny_config if args.config == "tiny" else full_config)(**over)
    model, losses = train(cfg, task_dirs, args.steps, args.batch_size, args.lr,
                          seed=args.seed, pretrained=args.pretrained)
    save_checkpoint(model, args.out, {"losses": losses})
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
