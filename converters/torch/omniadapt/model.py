"""OmniAdaptPolicy: views -> DABN ResNet18 -> CBAM -> tokens -> transformer -> actions.

Inputs
  images  uint8 [B, N, 3, H, W], N = len(camera_names). Inside the model:
          x = (images / 255 - IMAGENET_MEAN[c]) / IMAGENET_STD[c]  (per RGB channel)
  qpos    float [B, 13]; normalized with the stored state mean/std buffers.
  task    int (eager) or int64 tensor [1] (ONNX): the DABN row of every layer.
Output
  actions float [B, T, 13], de-normalized with the stored action mean/std
  (+ spatial attention [B, N, h, w] from CBAM when return_attention=True).

Tokens: [proprio, view 0 (row-major h x w), view 1, ...]. Each image token is
proj(CBAM(feature)) + 2-D sine position (same for every view) + a learned view
embedding; the proprio token is MLP(normalized qpos) + a learned position.
"""

import torch
from torch import nn

from .backbone import ResNet18Backbone
from .cbam import CBAM
from .config import IMAGENET_MEAN, IMAGENET_STD, PolicyConfig
from .dabn import dabn_modules
from .decoder import build_decoder
from .position import sine_position_embedding
from .style_encoder import StyleEncoder, kl_divergence


class OmniAdaptPolicy(nn.Module):
    def __init__(self, cfg: PolicyConfig):
        super().__init__()
        self.cfg = cfg
        d, n = cfg.d_model, cfg.num_views
        self.register_buffer("image_mean", torch.tensor(IMAGENET_MEAN).reshape(1, 3, 1, 1))
        self.register_buffer("image_std", torch.tensor(IMAGENET_STD).reshape(1, 3, 1, 1))
        self.register_buffer("state_mean", torch.zeros(cfg.state_dim))
        self.register_buffer("state_std", torch.ones(cfg.state_dim))
        self.register_buffer("action_mean", torch.zeros(cfg.action_dim))
        self.register_buffer("action_std", torch.ones(cfg.action_dim))
        self.backbone = ResNet18Backbone(cfg.num_tasks, cfg.backbone_width, cfg.embedding_dim,
                                         cfg.route_hidden, cfg.bn_eps, cfg.bn_momentum)
        c = self.backbone.out_channels
        self.cbam = CBAM(c, cfg.cbam_reduction, gates=cfg.attention)
        self.proj = nn.Conv2d(c, d, kernel_size=1)
        self.register_buffer("pos", sine_position_embedding(d, *cfg.feature_size)[None],
                             persistent=False)
        self.view_embed = nn.Parameter(torch.randn(n, d) * 0.02)
        self.proprio_mlp = nn.Sequential(nn.Linear(cfg.state_dim, d), nn.ReLU(inplace=True),
                                         nn.Linear(d, d))
        self.proprio_pos = nn.Parameter(torch.randn(d) * 0.02)
        self.decoder = build_decoder(cfg)
        self.task_index = 0
        if cfg.norm == "frozen":
            for m in dabn_modules(self):
                m.frozen_statistics = True
            for p in self.backbone.parameters():
                p.requires_grad_(False)  # ACT's FrozenBatchNorm2d: statistics and affine fixed
        self.style = StyleEncoder(cfg) if cfg.cvae else None
        self.latent_proj = nn.Linear(cfg.latent_dim, d) if cfg.cvae else None

    # --- task / mode selection ----------------------------------------------------
    def set_task(self, task) -> None:
        """task: index or name."""
        self.task_index = self.cfg.task_names.index(task) if isinstance(task, str) else int(task)
        if not 0 <= self.task_index < self.cfg.num_tasks:
            raise IndexError(f"task {task} out of range")

    def set_dabn_mode(self, mode: str) -> None:
        """'freeze': eval uses running stats; 'adapt': batch stats + running-stat update."""
        if mode not in ("freeze", "adapt"):
            raise ValueError(mode)
        for m in dabn_modules(self):
            m.adapt = mode == "adapt"

    def set_normalization(self, state_mean, state_std, action_mean, action_std) -> None:
        with torch.no_grad():
            for name, v in (("state_mean", state_mean), ("state_std", state_std),
                            ("action_mean", action_mean), ("action_std", action_std)):
                getattr(self, name).copy_(torch.as_tensor(v, dtype=torch.float32))

    def trainable_parameters(self):
        return [p for p in self.parameters() if p.requires_grad]

    # --- forward --------------------------------------------------------------------
    def forward(self, images, qpos, task=None, embedding=None, normalized=False,
                return_attention=False, target=None, is_pad=None):
        """target [B, T, A] normalized actions: with the CVAE (cfg.cvae), its posterior's
        sample decodes and the KL term comes last in the returned tuple; without a target
        (inference, export) z = 0. Without the CVAE, target is ignored."""
        b, n, _, hi, wi = images.shape
        x = images.reshape(b * n, 3, hi, wi).float() / 255.0
        x = (x - self.image_mean) / self.image_std
        task = self.task_index if task is None else task
        f, att = self.cbam(self.backbone(x, task, embedding))
        h, w = f.shape[2], f.shape[3]
        pos = self.pos
        if (h, w) != tuple(pos.shape[2:]):
            pos = sine_position_embedding(self.cfg.d_model, h, w)[None].to(f.device)
        d = self.cfg.d_model
        f = (self.proj(f) + pos).reshape(b, n, d, h * w) + self.view_embed.reshape(1, n, d, 1)
        image_tokens = f.permute(0, 1, 3, 2).reshape(b, n * h * w, d)
        s = (qpos - self.state_mean) / self.state_std
        proprio = (self.proprio_mlp(s) + self.proprio_pos).reshape(b, 1, d)
        tokens = [proprio, image_tokens]
        kl = None
        if self.style is not None:
            z = qpos.new_zeros(b, self.cfg.latent_dim)
            if target is not None:
                mu, logvar = self.style(s, target, is_pad)
                z = mu + torch.randn_like(mu) * torch.exp(0.5 * logvar)
                kl = kl_divergence(mu, logvar)
            tokens.insert(0, self.latent_proj(z).reshape(b, 1, d))
        actions = self.decoder(torch.cat(tokens, dim=1))
        if not normalized:
            actions = actions * self.action_std + self.action_mean
        out = [actions]
        if return_attention:
            out.append(att.reshape(b, n, h, w) if att is not None else None)
        if kl is not None:
            out.append(kl)
        return out[0] if len(out) == 1 else tuple(out)
