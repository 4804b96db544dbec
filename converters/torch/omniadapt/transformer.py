"""Pre-norm transformer layers written with plain ops (Linear, MatMul, Softmax,
LayerNorm), so the ONNX graph is simple and has no fused attention op."""

import torch
from torch import nn


class MultiHeadAttention(nn.Module):
    def __init__(self, d_model: int, nhead: int, dropout: float = 0.0):
        super().__init__()
        self.nhead = nhead
        self.head_dim = d_model // nhead
        self.q_proj = nn.Linear(d_model, d_model)
        self.k_proj = nn.Linear(d_model, d_model)
        self.v_proj = nn.Linear(d_model, d_model)
        self.out_proj = nn.Linear(d_model, d_model)
        self.dropout = nn.Dropout(dropout)

    def _heads(self, x):
        b, n = x.shape[0], x.shape[1]
        return x.reshape(b, n, self.nhead, self.head_dim).transpose(1, 2)

    def forward(self, query, key, value, key_padding_mask=None):
        """query [B, Lq, d], key/value [B, Lk, d] -> [B, Lq, d]. key_padding_mask [B, Lk]
        (True: not attended to) is for training only (ACT's style encoder); the exported
        policy has none."""
        b, lq = query.shape[0], query.shape[1]
        q = self._heads(self.q_proj(query)) * (self.head_dim ** -0.5)
        k = self._heads(self.k_proj(key))
        v = self._heads(self.v_proj(value))
        scores = q @ k.transpose(-1, -2)
        if key_padding_mask is not None:
            scores = scores.masked_fill(key_padding_mask[:, None, None, :], float("-inf"))
        attn = self.dropout(torch.softmax(scores, dim=-1))
        out = (attn @ v).transpose(1, 2).reshape(b, lq, self.nhead * self.head_dim)
        return self.out_proj(out)


class FeedForward(nn.Module):
    def __init__(self, d_model: int, dim_ff: int, dropout: float):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(d_model, dim_ff), nn.ReLU(inplace=True),
                                 nn.Dropout(dropout), nn.Linear(dim_ff, d_model))

    def forward(self, x):
        return self.net(x)


class EncoderLayer(nn.Module):
    """x = x + SelfAttn(LN(x)); x = x + FFN(LN(x))."""

    def __init__(self, d_model, nhead, dim_ff, dropout):
        super().__init__()
        self.norm1 = nn.LayerNorm(d_model)
        self.self_attn = MultiHeadAttention(d_model, nhead, dropout)
        self.norm2 = nn.LayerNorm(d_model)
        self.ffn = FeedForward(d_model, dim_ff, dropout)
        self.drop = nn.Dropout(dropout)

    def forward(self, x, key_padding_mask=None):
        h = self.norm1(x)
        x = x + self.drop(self.self_attn(h, h, h, key_padding_mask))
        return x + self.drop(self.ffn(self.norm2(x)))


class DecoderLayer(nn.Module):
    """x = x + SelfAttn(LN(x)); x = x + CrossAttn(LN(x), memory); x = x + FFN(LN(x))."""

    def __init__(self, d_model, nhead, dim_ff, dropout):
        super().__init__()
        self.norm1 = nn.LayerNorm(d_model)
        self.self_attn = MultiHeadAttention(d_model, nhead, dropout)
        self.norm2 = nn.LayerNorm(d_model)
        self.cross_attn = MultiHeadAttention(d_model, nhead, dropout)
        self.norm3 = nn.LayerNorm(d_model)
        self.ffn = FeedForward(d_model, dim_ff, dropout)
        self.drop = nn.Dropout(dropout)

    def forward(self, x, memory):
        h = self.norm1(x)
        x = x + self.drop(self.self_attn(h, h, h))
        x = x + self.drop(self.cross_attn(self.norm2(x), memory, memory))
        return x + self.drop(self.ffn(self.norm3(x)))
