"""Policy configuration: one dataclass, two presets (full, tiny)."""

import dataclasses
import json
from dataclasses import dataclass, field
from typing import List, Tuple

VARIANTS = ("act", "hit")
ATTENTIONS = ("cbam", "channel", "spatial", "none")   # cbam.py
NORMS = ("dabn", "frozen")                            # dabn.py: DABN, or frozen statistics
LOSSES = ("chunk", "l1")                              # loss.py

# ImageNet statistics, applied inside the model after uint8 -> [0, 1].
IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)


@dataclass
class PolicyConfig:
    variant: str = "act"                 # "act" (encoder-decoder) or "hit" (decoder-only)
    camera_names: List[str] = field(default_factory=lambda: ["cam_high", "cam_chest", "cam_wrist"])
    task_names: List[str] = field(default_factory=lambda: ["task0"])
    image_size: Tuple[int, int] = (240, 320)   # (H, W) of every view
    state_dim: int = 13
    action_dim: int = 13
    chunk_size: int = 50                 # T
    # backbone: ResNet18 structure; width 64 is torchvision's resnet18
    backbone_width: int = 64
    embedding_dim: int = 64              # task embedding e_task
    route_hidden: int = 64               # hidden width of each DABN routing MLP
    bn_eps: float = 1e-5
    bn_momentum: float = 0.1
    cbam_reduction: int = 16
    # ablations and baselines (the paper's experiments): which CBAM gates, DABN or ACT's
    # frozen BatchNorm, ACT's CVAE style encoder (z = 0 at inference) and its loss
    attention: str = "cbam"
    norm: str = "dabn"
    cvae: bool = False
    latent_dim: int = 32
    kl_weight: float = 10.0
    loss: str = "chunk"
    # transformer
    d_model: int = 512
    nhead: int = 8
    dim_feedforward: int = 3200
    num_encoder_layers: int = 4          # "act" only
    num_decoder_layers: int = 7          # "act": decoder layers; "hit": layers of the stack
    dropout: float = 0.1

    def __post_init__(self):
        self.image_size = tuple(int(v) for v in self.image_size)
        self.camera_names = list(self.camera_names)
        self.task_names = list(self.task_names)
        for name, value, allowed in (("variant", self.variant, VARIANTS), ("attention", self.attention, ATTENTIONS),
                                     ("norm", self.norm, NORMS), ("loss", self.loss, LOSSES)):
            if value not in allowed:
                raise ValueError(f"{name} must be one of {allowed}, got {value!r}")
        if self.cvae and self.variant != "act":
            raise ValueError("the CVAE style encoder is ACT's: it needs variant 'act'")
        if self.d_model % self.nhead:
            raise ValueError("d_model must be divisible by nhead")
        if self.d_model % 4:
            raise ValueError("d_model must be divisible by 4 (2-D sine embedding)")
        if not self.task_names or not self.camera_names:
            raise ValueError("need at least one task and one camera")

    @property
    def num_views(self) -> int:
        return len(self.camera_names)

    @property
    def num_tasks(self) -> int:
        return len(self.task_names)

    @property
    def feature_size(self) -> Tuple[int, int]:
        """(h, w) of the layer4 feature map for image_size."""
        def down(n, k, s, p):
            return (n + 2 * p - k) // s + 1
        out = []
        for n in self.image_size:
            n = down(n, 7, 2, 3)          # conv1
            n = down(n, 3, 2, 1)          # maxpool
            for _ in range(3):            # layer2..4 stride-2 convs
                n = down(n, 3, 2, 1)
            out.append(n)
        return tuple(out)

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["image_size"] = list(self.image_size)
        return d

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_dict(cls, d: dict) -> "PolicyConfig":
        names = {f.name for f in dataclasses.fields(cls)}
        return cls(**{k: v for k, v in d.items() if k in names})


def full_config(**overrides) -> PolicyConfig:
    """The paper's setting: 3 views at 240x320, resnet18, d_model 512, T = 50."""
    return PolicyConfig(**overrides)


def tiny_config(**overrides) -> PolicyConfig:
    """A seconds-on-CPU configuration for tests and golden vectors."""
    base = dict(
        camera_names=["cam_high", "cam_wrist"],
        task_names=["task_a", "task_b"],
        image_size=(32, 40),
        chunk_size=4,
        backbone_width=4,
        route_hidden=16,
        d_model=32,
        nhead=4,
        dim_feedforward=64,
        num_encoder_layers=1,
        num_decoder_layers=2,
        dropout=0.0,
    )
    base.update(overrides)
    return PolicyConfig(**base)
