"""Offline training over ACT-layout episodes, one data directory per task.

Trains the DABN routing MLPs and task embeddings, CBAM, projection, proprio MLP and
transformer; the backbone convs stay frozen (asserted before and after). Every
task's episodes are read into memory once; batches are single-task, tasks taken
round-robin, samples drawn with replacement. The last --val-episodes episodes of
each task are held out: never trained on, their loss evaluated every --val-every
steps and at the end. The loss (loss.py) is on normalized actions. Progress goes to
stderr about every 2 s; the checkpoint's extra holds the loss history.

  python3 -m omniadapt.train --task pick=DIR [--task pour=DIR2] --config tiny \\
      --steps 3000 [--time-budget 600] --out ckpt.pt
"""

import argparse
import math
import sys
import time
from dataclasses import dataclass

import numpy as np
import torch

from .backbone import load_torchvision_resnet18
from .checkpoint import save_checkpoint
from .config import ATTENTIONS, LOSSES, NORMS, full_config, tiny_config
from .data import EpisodeDataset, episode_paths, normalization_stats, random_shift
from .loss import chunk_loss, l1_loss
from .model import OmniAdaptPolicy

MAX_HELD_OUT_SAMPLES = 256   # per task, evenly spaced over its held-out timesteps
FINAL_LOSS_STEPS = 50        # the summary's train loss is the mean of the last ones
LR_SCHEDULES = ("constant", "cosine")
AUGMENTS = ("none", "shift")


@dataclass
class Task:
    index: int
    name: str
    data: EpisodeDataset
    num_train: int           # the first num_train episodes (sorted by path) are trained on
    train: np.ndarray        # their sample indices into data
    held_out: np.ndarray     # the fixed evaluation subset of the other episodes' samples


def load_task(index, name, directory, cfg, val_episodes=None) -> Task:
    """val_episodes None: 1 held-out episode when the task has at least 4, else 0."""
    paths = episode_paths(directory)
    held = (1 if len(paths) >= 4 else 0) if val_episodes is None else val_episodes
    if not 0 <= held < len(paths):
        raise ValueError(f"task {name}: cannot hold out {held} of {len(paths)} episodes")
    data = EpisodeDataset(paths, cfg.camera_names, cfg.chunk_size, task_index=index)
    if data.image_size != cfg.image_size:
        raise ValueError(f"task {name}: episodes are {data.image_size[0]}x{data.image_size[1]}, "
                         f"the config wants {cfg.image_size[0]}x{cfg.image_size[1]} (--image-size)")
    num_train = len(paths) - held
    held_out = np.flatnonzero(data.episode >= num_train)
    pick = np.linspace(0, len(held_out) - 1, min(len(held_out), MAX_HELD_OUT_SAMPLES))
    return Task(index, name, data, num_train, np.flatnonzero(data.episode < num_train),
                held_out[np.round(pick).astype(int)])


def load_tasks(cfg, task_dirs, val_episodes, log):
    tasks = []
    for k, (name, directory) in enumerate(task_dirs.items()):
        start = time.monotonic()
        t = load_task(k, name, directory, cfg, val_episodes)
        log(f"task {name}: {len(t.data.paths)} episodes ({t.num_train} trained on, "
            f"{len(t.data.paths) - t.num_train} held out), {len(t.data)} timesteps, "
            f"{t.data.images.nbytes / 2**30:.2f} GiB, read in {time.monotonic() - start:.1f} s")
        tasks.append(t)
    return tasks


def batches(tasks, batch_size: int, rng: np.random.Generator):
    """Endless (task, sample indices): tasks round-robin, training samples with replacement."""
    while True:
        for task in tasks:
            yield task, rng.choice(task.train, batch_size)


def batch_loss(model, batch, images):
    """The config's loss on normalized actions (chunk loss, or ACT's L1), plus ACT's
    kl_weight * KL for the CVAE."""
    cfg = model.cfg
    target = (batch["actions"] - model.action_mean) / model.action_std
    out = model(images, batch["qpos"], task=int(batch["task"][0]), normalized=True, target=target,
                is_pad=batch["is_pad"])
    pred, kl = out if cfg.cvae else (out, None)
    loss = (chunk_loss if cfg.loss == "chunk" else l1_loss)(pred, target, batch["is_pad"])
    return loss if kl is None else loss + cfg.kl_weight * kl


def held_out_loss(model, tasks, batch_size: int) -> float:
    """Mean chunk loss over every task's held-out subset, in eval mode (DABN frozen on
    the task's running statistics, no dropout); leaves the model in train mode."""
    model.eval()
    total, count = 0.0, 0
    with torch.no_grad():
        for task in tasks:
            for i in range(0, len(task.held_out), batch_size):
                batch = task.data.batch(task.held_out[i:i + batch_size])
                total += float(batch_loss(model, batch, batch["images"])) * len(batch["task"])
                count += len(batch["task"])
    model.train()
    return total / count


def lr_factor(schedule: str, step: int, steps: int) -> float:
    """constant: 1; cosine: from 1 down to 0.1 at `steps`."""
    if schedule == "constant":
        return 1.0
    return 0.1 + 0.45 * (1 + math.cos(math.pi * min(step, steps) / steps))


class Progress:
    """A run's log: a line about every `every` seconds (steps done, mean loss since the
    last line, the latest held-out loss, speed, time), then the summary."""

    def __init__(self, steps: int, log, every: float):
        self.steps, self.log, self.every = steps, log, every
        self.start = self.last_time = time.monotonic()
        self.last_step = 0

    def elapsed(self) -> float:
        return time.monotonic() - self.start

    def update(self, losses, val_losses) -> None:
        now, step = time.monotonic(), len(losses)
        if now - self.last_time < self.every:
            return
        held = f"  held-out {val_losses[-1][1]:.4f}" if val_losses else ""
        self.log(f"step {step}/{self.steps}  loss {np.mean(losses[self.last_step:]):.4f}{held}"
                 f"  {step / (now - self.start):.1f} steps/s  {now - self.start:.1f} s elapsed")
        self.last_time, self.last_step = now, step

    def summary(self, losses, val_losses, stop: str, seconds: float) -> None:
        held = f", held-out {val_losses[-1][1]:.4f}" if val_losses else ", no held-out episodes"
        self.log(f"done: {len(losses)} steps in {seconds:.1f} s ({len(losses) / seconds:.1f} "
                 f"steps/s), {stop}; train loss {np.mean(losses[-FINAL_LOSS_STEPS:]):.4f} "
                 f"(mean of the last {min(len(losses), FINAL_LOSS_STEPS)} steps){held}")


def assert_convs_frozen(model: OmniAdaptPolicy) -> None:
    convs = model.backbone.conv_parameters()
    if any(p.requires_grad for p in convs):
        raise AssertionError("backbone conv weights must be frozen")
    trainable = {id(p) for p in model.trainable_parameters()}
    if any(id(p) in trainable for p in convs):
        raise AssertionError("a backbone conv weight is in the optimizer")


def _stderr(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def train(cfg, task_dirs, steps: int, batch_size: int = 4, lr: float = 1e-4,
          weight_decay: float = 1e-4, seed: int = 0, pretrained: str = None, log=_stderr,
          val_episodes: int = None, val_every: int = 200, time_budget: float = 0.0,
          lr_schedule: str = "cosine", augment: str = "shift", progress_every: float = 2.0):
    """task_dirs: {task name: episode directory}; pretrained: optional local torchvision
    resnet18 state dict (.pth, needs backbone_width 64); time_budget: seconds of
    training (0 = none), the run stops at `steps` or the budget, whichever comes first.
    Deterministic given seed. Returns (model in eval mode, history) with history =
    {"losses": [per step], "val_losses": [[step, loss], ...], "train_seconds", "steps"}."""
    if lr_schedule not in LR_SCHEDULES or augment not in AUGMENTS:
        raise ValueError(f"lr_schedule must be one of {LR_SCHEDULES}, augment one of {AUGMENTS}")
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    cfg.task_names = list(task_dirs)
    model = OmniAdaptPolicy(cfg)
    if pretrained:
        load_torchvision_resnet18(model.backbone, pretrained)
    tasks = load_tasks(cfg, task_dirs, val_episodes, log)
    model.set_normalization(**normalization_stats(
        [p for t in tasks for p in t.data.paths[:t.num_train]]))
    has_held_out = any(len(t.held_out) for t in tasks)

    assert_convs_frozen(model)
    conv_before = [p.detach().clone() for p in model.backbone.conv_parameters()]
    opt = torch.optim.AdamW(model.trainable_parameters(), lr=lr, weight_decay=weight_decay)
    sched = torch.optim.lr_scheduler.LambdaLR(opt, lambda s: lr_factor(lr_schedule, s, steps))
    model.train()
    losses, val_losses = [], []
    stop = f"--steps {steps} reached"
    progress = Progress(steps, log, progress_every)
    for step, (task, indices) in zip(range(1, steps + 1), batches(tasks, batch_size, rng)):
        batch = task.data.batch(indices)
        images = random_shift(batch["images"], rng) if augment == "shift" else batch["images"]
        loss = batch_loss(model, batch, images)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        sched.step()
        losses.append(float(loss))
        if has_held_out and val_every and step % val_every == 0:
            val_losses.append([step, held_out_loss(model, tasks, batch_size)])
        progress.update(losses, val_losses)
        if time_budget and progress.elapsed() >= time_budget:
            stop = f"--time-budget {time_budget:g} s reached"
            break
    seconds = progress.elapsed()
    if has_held_out and (not val_losses or val_losses[-1][0] != len(losses)):
        val_losses.append([len(losses), held_out_loss(model, tasks, batch_size)])
    progress.summary(losses, val_losses, stop, seconds)

    assert_convs_frozen(model)
    for before, p in zip(conv_before, model.backbone.conv_parameters()):
        if not torch.equal(before, p):
            raise AssertionError("a backbone conv weight changed during training")
    history = {"losses": losses, "val_losses": val_losses, "train_seconds": seconds,
               "steps": len(losses)}
    return model.eval(), history


def _at_least(low, kind=int):
    """argparse type: a number >= low (bad values exit with usage, code 2)."""
    def parse(text):
        value = kind(text)
        if value < low:
            raise argparse.ArgumentTypeError(f"must be >= {low}, got {text}")
        return value
    parse.__name__ = kind.__name__
    return parse


def image_size(text):
    h, w = (int(v) for v in text.lower().split("x"))
    return h, w


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", action="append", required=True, metavar="NAME=DIR",
                    help="a task and its directory of episode_*.hdf5 (repeat for more tasks)")
    ap.add_argument("--config", choices=["tiny", "full"], default="tiny",
                    help="model preset (default tiny)")
    ap.add_argument("--variant", choices=["act", "hit"], default="act", help="head (default act)")
    ap.add_argument("--attention", choices=ATTENTIONS, default="cbam",
                    help="CBAM gates: cbam (both), channel (CAM), spatial (SAM), none (default cbam)")
    ap.add_argument("--norm", choices=NORMS, default="dabn",
                    help="dabn, or frozen: ACT's FrozenBatchNorm2d (statistics and affine fixed)")
    ap.add_argument("--cvae", action="store_true", help="ACT's CVAE style encoder (z = 0 at inference)")
    ap.add_argument("--loss", choices=LOSSES, default="chunk", help="chunk (the paper's) or l1 (ACT's)")
    ap.add_argument("--kl-weight", type=float, default=10.0, help="ACT's KL weight with --cvae (default 10)")
    ap.add_argument("--cameras", default=None, help="comma-separated camera names (view order)")
    ap.add_argument("--image-size", type=image_size, default=None, metavar="HxW",
                    help="HxW of the episodes' frames, e.g. 240x320")
    ap.add_argument("--chunk-size", type=_at_least(1), default=None, help="actions per chunk (T)")
    ap.add_argument("--steps", type=_at_least(1), default=20, help="optimizer steps (default 20)")
    ap.add_argument("--time-budget", type=_at_least(0, float), default=0.0, metavar="SECONDS",
                    help="stop after this much training time, if before --steps (default 0 = none)")
    ap.add_argument("--batch-size", type=_at_least(1), default=4, help="samples per step (default 4)")
    ap.add_argument("--lr", type=float, default=1e-4, help="peak learning rate (default 1e-4)")
    ap.add_argument("--lr-schedule", choices=LR_SCHEDULES, default="cosine",
                    help="cosine: decay to 10%% of --lr over --steps (default cosine)")
    ap.add_argument("--augment", choices=AUGMENTS, default="shift",
                    help="shift: move each view by up to +-4 px, black fill (default shift)")
    ap.add_argument("--val-episodes", type=_at_least(0), default=None, metavar="K",
                    help="hold out the last K episodes of each task (default: 1 where a task "
                         "has at least 4 episodes, else 0)")
    ap.add_argument("--val-every", type=_at_least(0), default=200, metavar="STEPS",
                    help="evaluate the held-out loss every STEPS steps and at the end "
                         "(0: only at the end; default 200)")
    ap.add_argument("--seed", type=int, default=0, help="seeds init, sampling, augmentation")
    ap.add_argument("--pretrained", default=None, metavar="FILE",
                    help="local torchvision resnet18 state dict (.pth); needs backbone width 64 "
                         "(--config full)")
    ap.add_argument("--threads", type=_at_least(1), default=2, help="torch CPU threads (default 2)")
    ap.add_argument("--verbose", action="store_true", help="a progress line after every step")
    ap.add_argument("--out", required=True, help="checkpoint to write")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    task_dirs = {}
    for spec in args.task:
        name, sep, d = spec.partition("=")
        if not sep or not name or not d:
            ap.error(f"--task expects NAME=DIR, got {spec!r}")
        task_dirs[name] = d
    over = {"variant": args.variant, "attention": args.attention, "norm": args.norm, "cvae": args.cvae,
            "loss": args.loss, "kl_weight": args.kl_weight}
    if args.cameras:
        over["camera_names"] = args.cameras.split(",")
    if args.image_size:
        over["image_size"] = args.image_size
    if args.chunk_size:
        over["chunk_size"] = args.chunk_size
    cfg = (tiny_config if args.config == "tiny" else full_config)(**over)
    model, history = train(cfg, task_dirs, args.steps, args.batch_size, args.lr,
                           seed=args.seed, pretrained=args.pretrained,
                           val_episodes=args.val_episodes, val_every=args.val_every,
                           time_budget=args.time_budget, lr_schedule=args.lr_schedule,
                           augment=args.augment, progress_every=0 if args.verbose else 2.0)
    save_checkpoint(model, args.out, history)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
