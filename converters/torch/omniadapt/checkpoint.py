"""Checkpoint = {"format": "omniadapt-checkpoint", "version": 1, "config": dict, "state_dict": ...}."""

import torch

from .config import PolicyConfig
from .model import OmniAdaptPolicy

FORMAT = "omniadapt-checkpoint"


def save_checkpoint(model: OmniAdaptPolicy, path: str, extra: dict = None) -> None:
    torch.save({"format": FORMAT, "version": 1, "config": model.cfg.to_dict(),
                "state_dict": model.state_dict(), "extra": extra or {}}, path)


def load_checkpoint(path: str) -> OmniAdaptPolicy:
    ckpt = torch.load(path, map_location="cpu")
    if not isinstance(ckpt, dict) or ckpt.get("format") != FORMAT:
        raise ValueError(f"{path}: not an omniadapt checkpoint")
    model = OmniAdaptPolicy(PolicyConfig.from_dict(ckpt["config"]))
    model.load_state_dict(ckpt["state_dict"])
    return model.eval()
