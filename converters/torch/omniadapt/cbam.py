"""CBAM (Woo et al. 2018) on one view's layer4 features; weights shared across views.

channel gate: sigmoid(MLP(avgpool(x)) + MLP(maxpool(x))), MLP = Linear(C, C/r), ReLU,
              Linear(C/r, C), shared by both paths
spatial gate: sigmoid(conv7x7([max over C; mean over C])), one 2->1 conv with bias
              (no BatchNorm, unlike the CBAM reference code)
PolicyConfig.attention picks the gates: "cbam" (both), "channel" (CAM only), "spatial" (SAM
only), "none" (the features pass unchanged): the paper's attention ablation. Without the
spatial gate there is no attention map (None).
"""

import torch
from torch import nn


ATTENTIONS = ("cbam", "channel", "spatial", "none")


class CBAM(nn.Module):
    def __init__(self, channels: int, reduction: int = 16, kernel_size: int = 7, gates: str = "cbam"):
        super().__init__()
        if gates not in ATTENTIONS:
            raise ValueError(f"attention must be one of {ATTENTIONS}, got {gates!r}")
        hidden = max(channels // reduction, 1)
        self.mlp = None
        if gates in ("cbam", "channel"):
            self.mlp = nn.Sequential(nn.Linear(channels, hidden), nn.ReLU(inplace=True),
                                     nn.Linear(hidden, channels))
        self.spatial = None
        if gates in ("cbam", "spatial"):
            self.spatial = nn.Conv2d(2, 1, kernel_size, padding=kernel_size // 2)

    def forward(self, x: torch.Tensor):
        """x [B, C, h, w] -> (features [B, C, h, w], spatial attention [B, 1, h, w] or None)."""
        b, c = x.shape[0], x.shape[1]
        if self.mlp is not None:
            avg = self.mlp(x.mean(dim=(2, 3)))
            mx = self.mlp(x.amax(dim=(2, 3)))
            x = x * torch.sigmoid(avg + mx).reshape(b, c, 1, 1)
        if self.spatial is None:
            return x, None
        pooled = torch.cat([x.amax(dim=1, keepdim=True), x.mean(dim=1, keepdim=True)], dim=1)
        att = torch.sigmoid(self.spatial(pooled))
        return x * att, att
