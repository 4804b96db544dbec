"""2-D sine positional embedding (DETR, normalize=True, temperature 10000)."""

import math

import torch


def sine_position_embedding(d_model: int, h: int, w: int, temperature: float = 10000.0) -> torch.Tensor:
    """Returns [d_model, h, w]: first d/2 channels encode y, the last d/2 encode x;
    within each half, channels alternate sin, cos of the same frequency."""
    npf = d_model // 2
    eps, scale = 1e-6, 2 * math.pi
    y = torch.arange(1, h + 1, dtype=torch.float64).reshape(h, 1).expand(h, w)
    x = torch.arange(1, w + 1, dtype=torch.float64).reshape(1, w).expand(h, w)
    y = y / (h + eps) * scale
    x = x / (w + eps) * scale
    dim_t = torch.arange(npf, dtype=torch.float64)
    dim_t = temperature ** (2 * torch.div(dim_t, 2, rounding_mode="floor") / npf)

    def encode(v):
        p = v[:, :, None] / dim_t                      # [h, w, npf]
        return torch.stack([p[:, :, 0::2].sin(), p[:, :, 1::2].cos()], dim=3).flatten(2)

    pos = torch.cat([encode(y), encode(x)], dim=2)      # [h, w, d]
    return pos.permute(2, 0, 1).contiguous().float()
