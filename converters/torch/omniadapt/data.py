"""Episodes in the ACT HDF5 layout (synthetic ones: synthetic.py), held in memory.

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


def episode_paths(directory: str):
    paths = sorted(glob.glob(os.path.join(directory, "*.hdf5")))
    if not paths:
        raise FileNotFoundError(f"no .hdf5 episodes in {directory}")
    return paths


def _episode_shape(path, camera_names):
    """(length, (H, W)) of one episode, checking that every camera agrees with /action."""
    with h5py.File(path, "r") as f:
        length = f["/action"].shape[0]
        sizes = set()
        for cam in camera_names:
            shape = f[f"/observations/images/{cam}"].shape
            if shape[0] != length:
                raise ValueError(f"{path}: camera {cam} length differs from /action")
            sizes.add(tuple(shape[1:3]))
    if len(sizes) > 1:
        raise ValueError(f"{path}: cameras differ in image size {sorted(sizes)}")
    return length, sizes.pop()


class EpisodeDataset:
    """Every (episode, timestep) of ``paths``, read into memory once.

    Arrays over all S timesteps of all episodes, in path order: ``images`` uint8
    [S, N, 3, H, W] (views in camera order), ``qpos`` and ``action`` float32 [S, 13],
    ``episode`` [S] (index into paths). ``batch(indices)`` gathers samples by numpy
    indexing; ``ds[i]`` is one sample: images uint8 [N, 3, H, W], qpos float [13],
    actions float [T, 13], is_pad bool [T], task int64 []."""

    def __init__(self, paths, camera_names, chunk_size: int, task_index: int = 0):
        self.paths = list(paths)
        self.camera_names = list(camera_names)
        self.chunk_size = chunk_size
        self.task_index = task_index
        lengths, sizes = zip(*(_episode_shape(p, self.camera_names) for p in self.paths))
        if len(set(sizes)) > 1:
            raise ValueError(f"episodes differ in image size: {sorted(set(sizes))}")
        self.image_size = sizes[0]
        ends = np.cumsum(lengths)
        self.episode = np.repeat(np.arange(len(lengths)), lengths)
        self._last = np.repeat(ends - 1, lengths)   # each sample's episode's last timestep
        self.images = np.empty((ends[-1], len(self.camera_names), 3, *self.image_size), np.uint8)
        qpos, action = [], []
        for path, start, end in zip(self.paths, ends - lengths, ends):
            with h5py.File(path, "r") as f:
                for n, cam in enumerate(self.camera_names):
                    self.images[start:end, n] = f[f"/observations/images/{cam}"][()].transpose(0, 3, 1, 2)
                qpos.append(f["/observations/qpos"][()])
                action.append(f["/action"][()])
        self.qpos = np.concatenate(qpos).astype(np.float32)
        self.action = np.concatenate(action).astype(np.float32)

    def __len__(self):
        return len(self.episode)

    def __getitem__(self, i):
        if not 0 <= i < len(self):
            raise IndexError(i)
        return {k: v[0] for k, v in self.batch([i]).items()}

    def batch(self, indices):
        """Samples ``indices`` stacked: images [B, N, 3, H, W], qpos [B, 13],
        actions [B, T, 13], is_pad [B, T], task [B]."""
        i = np.asarray(indices, dtype=np.int64)
        steps = i[:, None] + np.arange(self.chunk_size)
        last = self._last[i][:, None]
        return {
            "images": torch.from_numpy(self.images[i]),
            "qpos": torch.from_numpy(self.qpos[i]),
            "actions": torch.from_numpy(self.action[np.minimum(steps, last)]),
            "is_pad": torch.from_numpy(steps > last),
            "task": torch.full((len(i),), self.task_index, dtype=torch.long),
        }


def random_shift(images: torch.Tensor, rng: np.random.Generator, pad: int = 4) -> torch.Tensor:
    """DrQ's augmentation: every view of every sample moved by its own random (dy, dx)
    in [-pad, pad] px; uncovered pixels are 0 (black, like the masked background).
    images uint8 [B, N, 3, H, W] -> same shape and dtype."""
    b, n, _, h, w = images.shape
    padded = images.new_zeros(b, n, 3, h + 2 * pad, w + 2 * pad)
    padded[..., pad:pad + h, pad:pad + w] = images
    offsets = rng.integers(0, 2 * pad + 1, size=(b, n, 2))
    out = torch.empty_like(images)
    for i, j in np.ndindex(b, n):
        y, x = offsets[i, j]
        out[i, j] = padded[i, j, :, y:y + h, x:x + w]
    return out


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
