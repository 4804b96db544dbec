"""The two action heads behind PolicyConfig.variant.

act: ACT-style encoder-decoder. The encoder runs over [proprio, image tokens];
     T learned action queries run through decoder layers (self-attention, then
     cross-attention to the encoder output).
hit: HIT-style decoder-only stack: full (non-causal) self-attention over
     [proprio, image tokens, T learned action tokens]; the last T outputs are read.
Both end in a LayerNorm and a Linear(d_model, action_dim) head (normalized actions).
"""

import torch
from torch import nn

from .transformer import DecoderLayer, EncoderLayer


def _batch(param: torch.Tensor, b: int) -> torch.Tensor:
    # B == 1 (the exported shape) avoids Expand, whose ONNX form carries shape arithmetic.
    x = param.unsqueeze(0)
    return x if b == 1 else x.expand(b, -1, -1)


class ActDecoder(nn.Module):
    def __init__(self, cfg):
        super().__init__()
        d = cfg.d_model
        args = (d, cfg.nhead, cfg.dim_feedforward, cfg.dropout)
        self.encoder = nn.ModuleList(EncoderLayer(*args) for _ in range(cfg.num_encoder_layers))
        self.encoder_norm = nn.LayerNorm(d)
        self.query_embed = nn.Parameter(torch.randn(cfg.chunk_size, d) * 0.02)
        self.decoder = nn.ModuleList(DecoderLayer(*args) for _ in range(cfg.num_decoder_layers))
        self.norm = nn.LayerNorm(d)
        self.head = nn.Linear(d, cfg.action_dim)

    def forward(self, tokens: torch.Tensor) -> torch.Tensor:
        """tokens [B, S, d] (proprio first) -> normalized actions [B, T, action_dim]."""
        memory = tokens
        for layer in self.encoder:
            memory = layer(memory)
        memory = self.encoder_norm(memory)
        x = _batch(self.query_embed, tokens.shape[0])
        for layer in self.decoder:
            x = layer(x, memory)
        return self.head(self.norm(x))


class HitDecoder(nn.Module):
    def __init__(self, cfg):
        super().__init__()
        d = cfg.d_model
        self.chunk_size = cfg.chunk_size
        self.action_tokens = nn.Parameter(torch.randn(cfg.chunk_size, d) * 0.02)
        self.layers = nn.ModuleList(EncoderLayer(d, cfg.nhead, cfg.dim_feedforward, cfg.dropout)
                                    for _ in range(cfg.num_decoder_layers))
        self.norm = nn.LayerNorm(d)
        self.head = nn.Linear(d, cfg.action_dim)

    def forward(self, tokens: torch.Tensor) -> torch.Tensor:
        x = torch.cat([tokens, _batch(self.action_tokens, tokens.shape[0])], dim=1)
        for layer in self.layers:
            x = layer(x)
        s = x.shape[1]
        return self.head(self.norm(x[:, s - self.chunk_size:]))


def build_decoder(cfg) -> nn.Module:
    return ActDecoder(cfg) if cfg.variant == "act" else HitDecoder(cfg)
