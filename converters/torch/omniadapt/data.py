"""Episodes in the ACT HDF5 layout (synthetic ones: synthetic.py).

One file per episode (``episode_<i>.hdf5``):
  /observations/images/<camera>  uint8 [L, H, W, 3]
  /observations/qpos             float [L, 13]
  /action                        float [L, 13]
  attrs: sim (bool); optional: task (str)
A sample is one timestep t of one episode: the images of every camera at t, qpos[t],
and the chunk action[t : t+T], padded with the last action (is_pad marks the padding).
"""

import glob
import os

import h5py
import numpy as np
import torch
from torch.utils.data import Dataset


def episode_paths(directory: str):
    paths = sorted(glob.glob(os.path.join(directory, "*.hdf5")))
    if not paths:
        raise FileNotFoundError(f"no .hdf5 episodes in {directory}")
    return paths


class EpisodeDataset(Dataset):
    """Every (episode, timestep) pair; items are dicts of tensors:
    images uint8 [N, 3, H, W], qpos float [13], actions float [T, 13], is_pad bool [T],
    task int64 []."""

    def __init__(self, paths, camera_names, chunk_size: int, task_index: int = 0):
        self.paths = list(paths)
        self.camera_names = list(camera_names)
        self.chunk_size = chunk_size
        self.task_index = task_index
        self.index = []
        for e, p in enumerate(self.paths):
            with h5py.File(p, "r") as f:
                length = f["/action"].shape[0]
                for cam in self.camera_names:
                    if f[f"/observations/images/{cam}"].shape[0] != length:
                        raise ValueError(f"{p}: camera {cam} length differs from /action")
            self.index += [(e, t) for t in range(length)]

    def __len__(self):
        return len(self.index)

    def __getitem__(self, i):
        e, t = self.index[i]
        with h5py.File(self.paths[e], "r") as f:
            images = np.stack([f[f"/observations/images/{c}"][t] for c in self.camera_names])
            qpos = f["/observations/qpos"][t]
            actions = f["/action"][t:t + self.chunk_size]
        n = actions.shape[0]
        is_pad = np.zeros(self.chunk_size, dtype=bool)
        if n < self.chunk_size:
            actions = np.concatenate([actions, np.repeat(actions[-1:], self.chunk_size - n, 0)])
            is_pad[n:] = True
        return {
            "images": torch.from_numpy(np.ascontiguousarray(images.transpose(0, 3, 1, 2))),
            "qpos": torch.from_numpy(qpos.astype(np.float32)),
            "actions": torch.from_numpy(actions.astype(np.float32)),
            "is_pad": torch.from_numpy(is_pad),
            "task": torch.tensor(self.task_index, dtype=torch.long),
        }


def normalization_stats(paths, min_std: float = 1e-2):
    """Mean/std of qpos and action over all timesteps (std clipped below at min_std)."""
    qpos, action = [], []
    for p in paths:
        with h5py.File(p, "r") as f:
            qpos.append(f["/observations/qpos"][()])
            action.append(f["/action"][()])
    qpos, action = np.concatenate(qpos), np.concatenate(action)
    return {
        "state_mean": qpos.mean(0).astype(np.float32),
        "state_std": np.maximum(qpos.std(0), min_std).astype(np.float32),
        "action_mean": action.mean(0).astype(np.float32),
        "action_std": np.maximum(action.std(0), min_std).astype(np.float32),
    }
