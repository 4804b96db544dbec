"""CBAM (Woo et al. 2018) on one view's layer4 features; weights shared across views.

channel gate: sigmoid(MLP(avgpool(x)) + MLP(maxpool(x))), MLP = Linear(C, C/r), ReLU,
              Linear(C/r, C), shared by both paths
spatial gate: sigmoid(conv7x7([max over C; mean over C])), one 2->1 conv with bias
              (no BatchNorm, unlike the CBAM reference code)
"""

import torch
from torch import nn


class CBAM(nn.Module):
    def __init__(self, channels: int, reduction: int = 16, kernel_size: int = 7):
        super().__init__()
        hidden = max(channels // reduction, 1)
        self.mlp = nn.Sequential(nn.Linear(channels, hidden), nn.ReLU(inplace=True),
                                 nn.Linear(hidden, channels))
        self.spatial = nn.Conv2d(2, 1, kernel_size, padding=kernel_size // 2)

    def forward(self, x: torch.Tensor):
        """x [B, C, h, w] -> (features [B, C, h, w], spatial attention [B, 1, h, w])."""
        b, c = x.shape[0], x.shape[1]
        avg = self.mlp(x.mean(dim=(2, 3)))
        mx = self.mlp(x.amax(dim=(2, 3)))
        x = x * torch.sigmoid(avg + mx).reshape(b, c, 1, 1)
        pooled = torch.cat([x.amax(dim=1, keepdim=True), x.mean(dim=1, keepdim=True)], dim=1)
        att = torch.sigmoid(self.spatial(pooled))
        return x * att, att
