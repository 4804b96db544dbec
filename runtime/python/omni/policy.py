"""A LeRobot-style policy over an OminiAdapt model file, for an existing Python eval loop.

    policy = omni.OmniPolicy("policy.omni", threads=2, task="pick")
    policy.reset()                                  # a new episode
    for observation in episode:
        action = policy.select_action(observation)  # float64 [action_dim], raw units

An observation is a dict with "observation.state" (state_dim values, raw units: the model
normalizes) and one image per view the model knows (metadata "camera_names"), under
"observation.images.<name>" (LeRobot's key) or "<name>": uint8 RGB, height x width x 3 (ACT's
HDF5 layout) or 3 x height x width, at the model's image size. Every call runs the model
once and returns ACT's temporal ensemble over the chunks predicted so far, as omni-robot's
command stage computes it (apps/robot/loop/temporal_ensembler.h), in the same order and
precision, so a replay through this class gives omni-robot replay's actions.
"""

import math

import numpy as np

from ._omni import Session


class TemporalEnsembler:
    """ACT's temporal ensembling: the action for step t is the mean of every stored chunk's
    prediction for t, weighted exp(-k * i) with i = 0 for the oldest, in float64."""

    def __init__(self, chunk_size, action_dim, k=0.01):
        if k < 0:
            raise ValueError(f"ensemble k must not be negative, got {k}")
        self.chunk_size, self.action_dim, self.k = chunk_size, action_dim, k
        self.chunks = []  # (start step, float32 [chunk_size, action_dim]), oldest first

    def clear(self):
        self.chunks = []

    def add(self, start, chunk):
        chunk = np.asarray(chunk, dtype=np.float32).reshape(self.chunk_size, self.action_dim)
        if self.chunks and start <= self.chunks[-1][0]:
            return False
        self.chunks.append((start, chunk))
        del self.chunks[:-self.chunk_size]  # older ones cannot cover a later step
        return True

    def action_at(self, step):
        """The ensembled action (float64 [action_dim]) for `step`, or None when no chunk covers it."""
        total, weight_sum, order = np.zeros(self.action_dim), 0.0, 0
        for start, chunk in self.chunks:
            offset = step - start
            if not 0 <= offset < self.chunk_size:
                continue
            w = math.exp(-self.k * order)
            total = total + w * chunk[offset].astype(np.float64)
            weight_sum += w
            order += 1
        return total / weight_sum if order else None


class OmniPolicy:
    def __init__(self, model, threads=1, task=None, dabn="freeze", ensemble_k=0.01, temporal_ensemble=True):
        self.session = Session(model, threads=threads)
        meta = self.session.metadata
        for key in ("camera_names", "image_size", "state_dim", "action_dim", "chunk_size"):
            if key not in meta:
                raise ValueError(f"{model}: not a policy model (no '{key}' in its metadata)")
        self.camera_names = list(meta["camera_names"])
        self.image_height, self.image_width = (int(v) for v in meta["image_size"])
        self.state_dim, self.action_dim, self.chunk_size = (int(meta[k]) for k in ("state_dim", "action_dim", "chunk_size"))
        self.task_names = list(meta.get("task_names", []))
        if task is not None:
            self.session.set_task(task)
        elif self.task_names:
            self.session.set_task(self.task_names[0])
        self.session.run()  # warm-up before adapt mode is on, as omni-robot does (it moves no statistics)
        if dabn != "freeze":
            self.session.set_dabn_mode(dabn)
        self.temporal_ensemble = temporal_ensemble
        self.ensembler = TemporalEnsembler(self.chunk_size, self.action_dim, ensemble_k)
        self.images = np.zeros((1, len(self.camera_names), 3, self.image_height, self.image_width), np.uint8)
        self.step = 0
        self.last_chunk = None

    def reset(self):
        """A new episode: no chunks, step 0, DABN statistics back to the trained ones."""
        self.ensembler.clear()
        self.step = 0
        self.last_chunk = None
        if any(name.startswith("DABN ") for name, _ in self.session.steps):
            self.session.reset_dabn()

    def _view(self, observation, name):
        for key in (f"observation.images.{name}", name):
            if key in observation:
                image = np.asarray(observation[key])
                break
        else:
            raise KeyError(f"observation has no image for view '{name}' (observation.images.{name} or {name})")
        h, w = self.image_height, self.image_width
        if image.dtype != np.uint8:
            raise ValueError(f"view '{name}': expected uint8 RGB, got {image.dtype}")
        if image.shape == (h, w, 3):
            return image.transpose(2, 0, 1)
        if image.shape == (3, h, w):
            return image
        raise ValueError(f"view '{name}': expected {h}x{w}x3 or 3x{h}x{w}, got {'x'.join(map(str, image.shape))}")

    def predict_chunk(self, observation):
        """Runs the model on one observation: float32 [chunk_size, action_dim]."""
        for v, name in enumerate(self.camera_names):
            self.images[0, v] = self._view(observation, name)
        state = np.asarray(observation["observation.state"], dtype=np.float32).reshape(1, self.state_dim)
        return self.session.run({"images": self.images, "qpos": state})["actions"][0]

    def select_action(self, observation):
        """The action for this step (float64 [action_dim]): the ensemble, or the chunk's first
        action with temporal_ensemble=False. The first action of the chunk stays in last_chunk."""
        self.last_chunk = self.predict_chunk(observation)
        self.ensembler.add(self.step, self.last_chunk)
        action = self.ensembler.action_at(self.step) if self.temporal_ensemble else self.last_chunk[0].astype(np.float64)
        self.step += 1
        return action
