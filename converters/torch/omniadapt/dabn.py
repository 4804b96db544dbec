"""Dynamic Adaptive Batch Normalization (DABN).

One DABN replaces one BatchNorm2d of the backbone. It keeps K per-task running
statistics and produces its affine parameters from the task embedding:

    [gamma; beta] = fc2(relu(fc1(e_task)))          (one routing MLP per DABN layer)
    y = (x - mu_k) / sqrt(var_k + eps) * gamma + beta

The paper writes the denominator as sigma^2 + eps; we use the standard sqrt(var + eps).

Statistics: eval ("freeze") uses task k's running mean/var. Training, and the
"adapt" mode, normalize with the batch statistics (biased variance over N, H, W)
and update task k's running stats with PyTorch's rule
    running = (1 - momentum) * running + momentum * batch_stat
where the variance fed into the running estimate is the unbiased one, n / (n - 1).
This is exactly nn.BatchNorm2d's train-mode behaviour, per task.

ONNX: under torch.onnx.export a DABN becomes one node ``omniadapt::DABN`` (see
``DABN_ONNX_CONTRACT`` below and converters/torch/README.md).
"""

import copy

import torch
import torch.nn.functional as F
from torch import nn

ONNX_DOMAIN = "omniadapt"
ONNX_DOMAIN_VERSION = 1

DABN_ONNX_CONTRACT = """\
omniadapt::DABN (domain "omniadapt", version 1), one node per backbone BatchNorm.
Inputs (all but X and task are initializers):
  0 X             float [N, C, H, W]
  1 task          int64 [1]   graph input "task"; row index into the tables, 0 <= task < K
  2 running_mean  float [K, C]
  3 running_var   float [K, C]
  4 gamma         float [K, C]  routing MLP evaluated for every trained task embedding
  5 beta          float [K, C]
  6 route_w1      float [Hr, E] routing MLP, for an unseen embedding e [E]:
  7 route_b1      float [Hr]      gb = route_w2 @ relu(route_w1 @ e + route_b1) + route_b2
  8 route_w2      float [2C, Hr]  gamma = gb[0:C], beta = gb[C:2C]
  9 route_b2      float [2C]
Attributes: epsilon (float), momentum (float), num_tasks (int, = K).
Output Y float [N, C, H, W]:
  freeze: Y = (X - running_mean[t]) / sqrt(running_var[t] + epsilon) * gamma[t] + beta[t]
  adapt (runtime mode, = PyTorch train-mode BN): mean/var = biased batch statistics of X
  over N, H, W; Y uses them instead of the running stats; then, with n = N*H*W,
  running_mean[t] = (1-momentum)*running_mean[t] + momentum*mean,
  running_var[t]  = (1-momentum)*running_var[t]  + momentum*var*n/(n-1).
"""


class RoutingMLP(nn.Module):
    """e_task [E] -> [gamma; beta] [2C]. Starts at gamma = 1, beta = 0 for every task."""

    def __init__(self, embedding_dim: int, hidden_dim: int, num_features: int):
        super().__init__()
        self.fc1 = nn.Linear(embedding_dim, hidden_dim)
        self.fc2 = nn.Linear(hidden_dim, 2 * num_features)
        nn.init.zeros_(self.fc2.weight)
        with torch.no_grad():
            self.fc2.bias.copy_(torch.cat([torch.ones(num_features), torch.zeros(num_features)]))

    def forward(self, e: torch.Tensor) -> torch.Tensor:
        return self.fc2(torch.relu(self.fc1(e)))


class _DABNExport(torch.autograd.Function):
    """Eval-mode DABN whose ONNX form is a single omniadapt::DABN node."""

    @staticmethod
    def forward(ctx, x, task, rm, rv, gt, bt, w1, b1, w2, b2, eps, momentum, num_tasks, shape):
        k = int(task.reshape(-1)[0])
        return F.batch_norm(x, rm[k], rv[k], gt[k], bt[k], False, 0.0, eps)

    @staticmethod
    def symbolic(g, x, task, rm, rv, gt, bt, w1, b1, w2, b2, eps, momentum, num_tasks, shape):
        y = g.op(f"{ONNX_DOMAIN}::DABN", x, task, rm, rv, gt, bt, w1, b1, w2, b2,
                 epsilon_f=float(eps), momentum_f=float(momentum), num_tasks_i=int(num_tasks))
        # The exporter cannot infer a custom op's output shape; the Shape arithmetic it
        # leaves downstream is folded by onnx_passes.clean_graph.
        y.setType(x.type().with_sizes(list(shape)))
        return y


class DABN(nn.Module):
    """BatchNorm2d with K per-task statistics and routed affine parameters.

    The backbone calls ``bind(task, embedding)`` around each forward;
    ``task`` is an int (eager) or an int64 tensor [1] (ONNX export).
    """

    def __init__(self, num_features: int, num_tasks: int, embedding_dim: int = 64,
                 hidden_dim: int = 64, eps: float = 1e-5, momentum: float = 0.1):
        super().__init__()
        self.num_features = num_features
        self.num_tasks = num_tasks
        self.eps = eps
        self.momentum = momentum
        self.route = RoutingMLP(embedding_dim, hidden_dim, num_features)
        self.register_buffer("running_mean", torch.zeros(num_tasks, num_features))
        self.register_buffer("running_var", torch.ones(num_tasks, num_features))
        self.register_buffer("num_batches_tracked", torch.zeros(num_tasks, dtype=torch.long))
        self.adapt = False          # eval-time online adaptation (see module docstring)
        # ACT's FrozenBatchNorm2d: the running statistics are used in training too and never
        # move (PolicyConfig.norm "frozen"; the routing then stays out of the optimizer).
        self.frozen_statistics = False
        self._task = 0
        self._embedding = None

    def bind(self, task, embedding) -> None:
        self._task = task
        self._embedding = embedding

    def affine(self, embedding: torch.Tensor):
        gb = self.route(embedding)
        return gb[..., :self.num_features], gb[..., self.num_features:]

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if torch.onnx.is_in_onnx_export():
            return self._export_forward(x)
        k = self._task if isinstance(self._task, int) else int(self._task.reshape(-1)[0])
        if not 0 <= k < self.num_tasks:
            raise IndexError(f"task index {k} out of range [0, {self.num_tasks})")
        if self._embedding is None:
            raise RuntimeError("DABN used before bind(task, embedding)")
        gamma, beta = self.affine(self._embedding)
        if (self.training and not self.frozen_statistics) or self.adapt:
            return self._batch_stats_forward(x, k, gamma, beta)
        return F.batch_norm(x, self.running_mean[k], self.running_var[k], gamma, beta,
                            False, 0.0, self.eps)

    def _batch_stats_forward(self, x, k, gamma, beta):
        n = x.numel() // x.shape[1]
        if n < 2:
            raise ValueError("DABN needs more than 1 value per channel for batch statistics")
        mean = x.mean(dim=(0, 2, 3))
        var = x.var(dim=(0, 2, 3), unbiased=False)
        with torch.no_grad():
            m = self.momentum
            self.running_mean[k].mul_(1 - m).add_(m * mean.detach())
            self.running_var[k].mul_(1 - m).add_(m * var.detach() * (n / (n - 1)))
            self.num_batches_tracked[k] += 1
        shape = (1, -1, 1, 1)
        return ((x - mean.reshape(shape)) * torch.rsqrt(var.reshape(shape) + self.eps)
                * gamma.reshape(shape) + beta.reshape(shape))

    # --- export ---------------------------------------------------------------------
    def set_export_tables(self, embeddings: torch.Tensor) -> None:
        """Evaluates the routing MLP for every task embedding [K, E] into gamma/beta tables."""
        with torch.no_grad():
            gamma, beta = self.affine(embeddings)
        for name, t in (("gamma_table", gamma), ("beta_table", beta)):
            if name in self._buffers:
                self._buffers[name] = t.clone()
            else:
                self.register_buffer(name, t.clone())

    def _export_forward(self, x):
        if "gamma_table" not in self._buffers:
            raise RuntimeError("call set_export_tables() before ONNX export")
        if isinstance(self._task, int):
            raise RuntimeError("ONNX export needs the task as an int64 tensor input")
        r = self.route
        return _DABNExport.apply(x, self._task, self.running_mean, self.running_var,
                                 self.gamma_table, self.beta_table,
                                 r.fc1.weight, r.fc1.bias, r.fc2.weight, r.fc2.bias,
                                 self.eps, self.momentum, self.num_tasks,
                                 tuple(int(v) for v in x.shape))


def dabn_modules(module: nn.Module):
    return [m for m in module.modules() if isinstance(m, DABN)]


def plain_batchnorm(dabn: DABN, task: int, embedding: torch.Tensor) -> nn.BatchNorm2d:
    """An nn.BatchNorm2d equal to ``dabn`` frozen at task ``task`` with ``embedding``."""
    bn = nn.BatchNorm2d(dabn.num_features, eps=dabn.eps, momentum=dabn.momentum)
    with torch.no_grad():
        gamma, beta = dabn.affine(embedding)
        bn.weight.copy_(gamma)
        bn.bias.copy_(beta)
        bn.running_mean.copy_(dabn.running_mean[task])
        bn.running_var.copy_(dabn.running_var[task])
        bn.num_batches_tracked.copy_(dabn.num_batches_tracked[task])
    return bn


def replace_dabn_with_batchnorm(root: nn.Module, task: int, embedding: torch.Tensor) -> nn.Module:
    """Returns a deep copy of ``root`` whose DABN layers are plain BatchNorm2d for ``task``."""
    root = copy.deepcopy(root)
    for parent in list(root.modules()):
        for name, child in list(parent.named_children()):
            if isinstance(child, DABN):
                setattr(parent, name, plain_batchnorm(child, task, embedding))
    return root
