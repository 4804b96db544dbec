"""Writes a small synthetic dataset in the ACT HDF5 layout (see data.py), for tests.

  python3 -m omniadapt.synthetic OUT_DIR [--episodes 3] [--length 12] [--image-size 32x40]
      [--cameras cam_high,cam_wrist] [--task NAME] [--seed 0]
"""

import argparse
import os
import sys

import h5py
import numpy as np


def write_synthetic_episodes(directory: str, camera_names, num_episodes: int = 3,
                             length: int = 12, image_size=(32, 40), dim: int = 13,
                             seed: int = 0, task: str = "task0"):
    """Writes smooth joint trajectories and images with a square that moves with qpos."""
    os.makedirs(directory, exist_ok=True)
    rng = np.random.default_rng(seed)
    h, w = image_size
    paths = []
    for e in range(num_episodes):
        phase = rng.uniform(0, 2 * np.pi, dim)
        freq = rng.uniform(0.1, 0.4, dim)
        t = np.arange(length + 1)[:, None]
        traj = (np.sin(freq * t + phase) * rng.uniform(0.2, 1.0, dim)).astype(np.float32)
        qpos, action = traj[:-1], traj[1:]
        path = os.path.join(directory, f"episode_{e}.hdf5")
        with h5py.File(path, "w") as f:
            f.attrs["sim"] = True
            f.attrs["task"] = task
            obs = f.create_group("observations")
            imgs = obs.create_group("images")
            for ci, cam in enumerate(camera_names):
                frames = rng.integers(0, 40, (length, h, w, 3), dtype=np.uint8)
                for i in range(length):
                    cy = int((np.sin(qpos[i, ci % dim]) * 0.4 + 0.5) * (h - 8))
                    cx = int((np.cos(qpos[i, (ci + 1) % dim]) * 0.4 + 0.5) * (w - 8))
                    frames[i, cy:cy + 8, cx:cx + 8, ci % 3] = 255
                imgs.create_dataset(cam, data=frames)
            obs.create_dataset("qpos", data=qpos)
            f.create_dataset("action", data=action)
        paths.append(path)
    return paths


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("--episodes", type=int, default=3)
    ap.add_argument("--length", type=int, default=12)
    ap.add_argument("--image-size", default="32x40")
    ap.add_argument("--cameras", default="cam_high,cam_wrist")
    ap.add_argument("--task", default="task0")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    size = tuple(int(v) for v in args.image_size.lower().split("x"))
    paths = write_synthetic_episodes(args.out, args.cameras.split(","), args.episodes,
                                     args.length, size, seed=args.seed, task=args.task)
    print(f"wrote {len(paths)} episodes to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
