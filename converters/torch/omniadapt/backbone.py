"""ResNet18 structure (torchvision's BasicBlock) through layer4, every BatchNorm a DABN.

Module names match torchvision.models.resnet18, so its conv weights load directly
(``load_torchvision_resnet18``). Conv weights are frozen (requires_grad False);
only the DABN routing MLPs and the task embeddings train. ``width`` = 64 is
torchvision's resnet18; smaller widths scale every stage (tiny test models).
"""

from functools import partial

import torch
from torch import nn
from torchvision.models.resnet import BasicBlock, conv1x1

from .dabn import DABN, dabn_modules


class ResNet18Backbone(nn.Module):
    def __init__(self, num_tasks: int, width: int = 64, embedding_dim: int = 64,
                 route_hidden: int = 64, eps: float = 1e-5, momentum: float = 0.1):
        super().__init__()
        norm = partial(DABN, num_tasks=num_tasks, embedding_dim=embedding_dim,
                       hidden_dim=route_hidden, eps=eps, momentum=momentum)
        self.out_channels = 8 * width
        self.inplanes = width
        self.conv1 = nn.Conv2d(3, width, kernel_size=7, stride=2, padding=3, bias=False)
        self.bn1 = norm(width)
        self.relu = nn.ReLU(inplace=True)
        self.maxpool = nn.MaxPool2d(kernel_size=3, stride=2, padding=1)
        self.layer1 = self._make_layer(norm, width, 2, 1)
        self.layer2 = self._make_layer(norm, 2 * width, 2, 2)
        self.layer3 = self._make_layer(norm, 4 * width, 2, 2)
        self.layer4 = self._make_layer(norm, 8 * width, 2, 2)
        # One learned 64-d embedding per task, shared by all DABN layers.
        self.task_embeddings = nn.Parameter(torch.randn(num_tasks, embedding_dim))
        for m in self.modules():
            if isinstance(m, nn.Conv2d):
                nn.init.kaiming_normal_(m.weight, mode="fan_out", nonlinearity="relu")
        self.freeze_convs()

    def _make_layer(self, norm, planes, blocks, stride):
        downsample = None
        if stride != 1 or self.inplanes != planes:
            downsample = nn.Sequential(conv1x1(self.inplanes, planes, stride), norm(planes))
        layers = [BasicBlock(self.inplanes, planes, stride, downsample, norm_layer=norm)]
        self.inplanes = planes
        layers += [BasicBlock(planes, planes, norm_layer=norm) for _ in range(1, blocks)]
        return nn.Sequential(*layers)

    def freeze_convs(self) -> None:
        for p in self.conv_parameters():
            p.requires_grad_(False)

    def conv_parameters(self):
        return [m.weight for m in self.modules() if isinstance(m, nn.Conv2d)]

    def bind(self, task, embedding=None, clear: bool = False) -> None:
        """Selects the task for every DABN: an int, or an int64 tensor [1] for export.

        ``embedding`` [E] overrides the task's learned embedding (an unseen task that
        reuses task ``task``'s running statistics)."""
        if embedding is None and not clear and not torch.onnx.is_in_onnx_export():
            k = task if isinstance(task, int) else int(task.reshape(-1)[0])
            embedding = self.task_embeddings[k]
        for m in dabn_modules(self):
            m.bind(task, embedding)

    def forward(self, x: torch.Tensor, task=0, embedding=None) -> torch.Tensor:
        """x [B, 3, H, W] normalized images -> layer4 features [B, 8*width, h, w]."""
        self.bind(task, embedding)
        try:
            x = self.maxpool(self.relu(self.bn1(self.conv1(x))))
            return self.layer4(self.layer3(self.layer2(self.layer1(x))))
        finally:
            self.bind(0, None, clear=True)


def load_torchvision_resnet18(backbone: ResNet18Backbone, state_dict_or_path) -> None:
    """Loads torchvision resnet18 weights (a state dict or a local .pth path).

    Convs are copied; each BatchNorm's weight/bias becomes its routing MLP's output
    bias (so every task starts at the pretrained affine) and its running stats are
    copied into every task's row. ``fc.*`` is ignored."""
    sd = state_dict_or_path
    if not isinstance(sd, dict):
        sd = torch.load(sd, map_location="cpu")
    modules = dict(backbone.named_modules())
    used = set()
    with torch.no_grad():
        for name, m in modules.items():
            if isinstance(m, nn.Conv2d):
                m.weight.copy_(sd[name + ".weight"])
                used.add(name + ".weight")
            elif isinstance(m, DABN):
                keys = [name + s for s in (".weight", ".bias", ".running_mean", ".running_var")]
                w, b, rm, rv = (sd[k] for k in keys)
                used.update(keys)
                m.route.fc2.bias.copy_(torch.cat([w, b]))
                m.running_mean.copy_(rm.expand_as(m.running_mean))
                m.running_var.copy_(rv.expand_as(m.running_var))
                nbt = name + ".num_batches_tracked"
                if nbt in sd:
                    m.num_batches_tracked.fill_(int(sd[nbt]))
                    used.add(nbt)
    missing = [k for k in sd if k not in used and not k.startswith("fc.")]
    if missing:
        raise KeyError(f"unexpected keys in resnet18 state dict: {missing[:5]}")
