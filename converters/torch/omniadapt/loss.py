"""The paper's chunk loss.

    L = sum_{k=1..T} 0.95^(T-k) * ( ||a_hat_k - a_k||_2 + 0.2 * ||a_hat_k - a_hat_{k-1}||_2 )

||.||_2 is the Euclidean norm over the 13 action dims (not squared). The smoothness
term of k = 1 is zero (there is no a_hat_0). Padded steps (is_pad) contribute
nothing: both terms of a padded k are dropped. The per-sample sums are averaged over
the batch. Training computes it on normalized actions.
"""

import torch


def chunk_loss(pred: torch.Tensor, target: torch.Tensor, is_pad: torch.Tensor = None,
               decay: float = 0.95, smooth_weight: float = 0.2) -> torch.Tensor:
    """pred, target [B, T, D]; is_pad bool [B, T] (True = padding) -> scalar."""
    b, t, _ = pred.shape
    accuracy = torch.linalg.vector_norm(pred - target, dim=-1)               # [B, T]
    velocity = torch.linalg.vector_norm(pred[:, 1:] - pred[:, :-1], dim=-1)  # [B, T-1]
    velocity = torch.cat([velocity.new_zeros(b, 1), velocity], dim=1)
    k = torch.arange(1, t + 1, dtype=pred.dtype, device=pred.device)
    weight = decay ** (t - k)                                                # [T]
    per_step = weight * (accuracy + smooth_weight * velocity)
    if is_pad is not None:
        per_step = per_step * (~is_pad).to(pred.dtype)
    return per_step.sum(dim=1).mean()


def l1_loss(pred: torch.Tensor, target: torch.Tensor, is_pad: torch.Tensor = None) -> torch.Tensor:
    """ACT's reconstruction loss: mean absolute error over every step and dim, padded steps
    counted as zero (ACT's own normalization)."""
    err = (pred - target).abs()
    if is_pad is not None:
        err = err * (~is_pad).unsqueeze(-1).to(pred.dtype)
    return err.mean()
