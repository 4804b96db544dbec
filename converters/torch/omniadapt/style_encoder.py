"""ACT's CVAE style encoder (Zhao et al. 2023), for the ACT baseline (PolicyConfig.cvae).

Training: a transformer encoder over [CLS, proprio, the T normalized target actions] (padded
steps masked out of the attention) gives the posterior q(z | actions, qpos) = N(mu, sigma^2)
of a latent style z (latent_dim); the policy decodes with a sample of it (reparameterized)
and the loss adds kl_weight * KL(q || N(0, I)). Inference (and the ONNX export): z = 0, the
prior's mean, as ACT does; the latent token is then a constant.
"""

import torch
from torch import nn

from .transformer import EncoderLayer


class StyleEncoder(nn.Module):
    def __init__(self, cfg):
        super().__init__()
        d = cfg.d_model
        self.cls = nn.Parameter(torch.randn(1, d) * 0.02)
        self.qpos_proj = nn.Linear(cfg.state_dim, d)
        self.action_proj = nn.Linear(cfg.action_dim, d)
        self.pos = nn.Parameter(torch.randn(cfg.chunk_size + 2, d) * 0.02)
        self.layers = nn.ModuleList(EncoderLayer(d, cfg.nhead, cfg.dim_feedforward, cfg.dropout)
                                    for _ in range(max(cfg.num_encoder_layers, 1)))
        self.to_latent = nn.Linear(d, 2 * cfg.latent_dim)
        self.latent_dim = cfg.latent_dim

    def forward(self, qpos: torch.Tensor, actions: torch.Tensor, is_pad: torch.Tensor = None):
        """qpos [B, S] and actions [B, T, A], both normalized -> (mu, logvar) [B, latent_dim]."""
        b = qpos.shape[0]
        x = torch.cat([self.cls.expand(b, 1, -1), self.qpos_proj(qpos)[:, None], self.action_proj(actions)], dim=1)
        x = x + self.pos[None]
        mask = None
        if is_pad is not None:
            keep = torch.zeros(b, 2, dtype=torch.bool, device=is_pad.device)
            mask = torch.cat([keep, is_pad], dim=1)  # True: not attended to
        for layer in self.layers:
            x = layer(x, key_padding_mask=mask)
        mu, logvar = self.to_latent(x[:, 0]).chunk(2, dim=-1)
        return mu, logvar


def kl_divergence(mu: torch.Tensor, logvar: torch.Tensor) -> torch.Tensor:
    """KL(N(mu, exp(logvar)) || N(0, I)), summed over the latent, mean over the batch."""
    return (-0.5 * (1 + logvar - mu.pow(2) - logvar.exp())).sum(dim=-1).mean()
