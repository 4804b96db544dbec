"""A small numpy evaluator for the ONNX op set our exports use (no onnxruntime here).

It is the oracle for the exported graphs: float tensors are evaluated in float64,
and ``omniadapt::DABN`` follows dabn.DABN_ONNX_CONTRACT, including the adapt mode
(``OnnxNumpy(model, dabn_mode="adapt")`` keeps and updates the running tables).
Only what our graphs need is implemented (Conv without groups/dilation, MaxPool
without ceil_mode, ...); anything else raises NotImplementedError.
"""

import numpy as np
import onnx
from onnx import numpy_helper


def _attrs(node):
    return {a.name: onnx.helper.get_attribute_value(a) for a in node.attribute}


def _f64(a):
    return a.astype(np.float64) if a.dtype == np.float32 else a


def _windows(x, kernel, strides, pads, fill):
    """x [N, C, H, W] -> [N, C, OH, OW, kh, kw] views of the padded input."""
    (kh, kw), (sh, sw) = kernel, strides
    x = np.pad(x, ((0, 0), (0, 0), (pads[0], pads[2]), (pads[1], pads[3])), constant_values=fill)
    v = np.lib.stride_tricks.sliding_window_view(x, (kh, kw), axis=(2, 3))
    return v[:, :, ::sh, ::sw]


def _conv(x, w, b=None, strides=(1, 1), pads=(0, 0, 0, 0), dilations=(1, 1), group=1, **_):
    if group != 1 or tuple(dilations) != (1, 1):
        raise NotImplementedError("Conv with groups or dilation")
    v = _windows(x, w.shape[2:], strides, pads, 0.0)
    y = np.einsum("nchwij,mcij->nmhw", v, w, optimize=True)
    return y if b is None else y + b.reshape(1, -1, 1, 1)


def _maxpool(x, kernel_shape, strides=(1, 1), pads=(0, 0, 0, 0), ceil_mode=0, dilations=(1, 1), **_):
    if ceil_mode or tuple(dilations) != (1, 1):
        raise NotImplementedError("MaxPool with ceil_mode or dilation")
    return _windows(x, kernel_shape, strides, pads, -np.inf).max(axis=(4, 5))


def _gemm(a, b, c=None, alpha=1.0, beta=1.0, transA=0, transB=0):
    a = a.T if transA else a
    b = b.T if transB else b
    y = alpha * (a @ b)
    return y if c is None else y + beta * c


def _layernorm(x, scale, bias=None, axis=-1, epsilon=1e-5, **_):
    axes = tuple(range(axis % x.ndim, x.ndim))
    mean = x.mean(axis=axes, keepdims=True)
    var = ((x - mean) ** 2).mean(axis=axes, keepdims=True)
    y = (x - mean) / np.sqrt(var + epsilon) * scale
    return y if bias is None else y + bias


def _softmax(x, axis=-1):
    e = np.exp(x - x.max(axis=axis, keepdims=True))
    return e / e.sum(axis=axis, keepdims=True)


def _slice(x, starts, ends, axes=None, steps=None):
    axes = range(len(starts)) if axes is None else axes
    steps = [1] * len(starts) if steps is None else steps
    idx = [slice(None)] * x.ndim
    for s, e, a, st in zip(starts, ends, axes, steps):
        idx[int(a)] = slice(int(s), int(e), int(st))
    return x[tuple(idx)]


def _reshape(x, shape, allowzero=0):
    shape = [x.shape[i] if (s == 0 and not allowzero) else int(s) for i, s in enumerate(shape)]
    return x.reshape(shape)


def _reduce(fn):
    def run(x, axes=None, keepdims=1, **_):
        return fn(x, axis=None if axes is None else tuple(axes), keepdims=bool(keepdims))
    return run


_ONNX_TO_NP = {1: np.float64, 6: np.int32, 7: np.int64, 9: np.bool_, 11: np.float64, 2: np.uint8}

OPS = {
    "Add": lambda a, b: a + b,
    "Sub": lambda a, b: a - b,
    "Mul": lambda a, b: a * b,
    "Div": lambda a, b: a // b if a.dtype.kind in "iu" and b.dtype.kind in "iu" else a / b,
    "Relu": lambda x: np.maximum(x, 0),
    "Sigmoid": lambda x: 1.0 / (1.0 + np.exp(-x)),
    "Identity": lambda x: x,
    "Equal": lambda a, b: a == b,
    "Where": lambda c, a, b: np.where(c, a, b),
    "MatMul": lambda a, b: a @ b,
    "Gemm": _gemm,
    "Conv": _conv,
    "MaxPool": _maxpool,
    "LayerNormalization": _layernorm,
    "Softmax": _softmax,
    "ReduceMean": _reduce(np.mean),
    "ReduceMax": _reduce(np.max),
    "Transpose": lambda x, perm=None: np.transpose(x, perm),
    "Reshape": _reshape,
    "Flatten": lambda x, axis=1: x.reshape(int(np.prod(x.shape[:axis])), -1),
    "Concat": lambda *xs, axis: np.concatenate(xs, axis=axis),
    "Unsqueeze": lambda x, axes: np.expand_dims(x, tuple(int(a) for a in axes)),
    "Squeeze": lambda x, axes=None: np.squeeze(x, None if axes is None else tuple(int(a) for a in axes)),
    "Gather": lambda x, i, axis=0: np.take(x, i, axis=axis),
    "Slice": _slice,
    "Shape": lambda x: np.array(x.shape, dtype=np.int64),
    "Cast": lambda x, to: x.astype(_ONNX_TO_NP[to]),
    "Expand": lambda x, shape: x * np.ones([int(s) for s in shape], dtype=x.dtype),
    "ConstantOfShape": lambda shape, value=None: np.full(
        [int(s) for s in shape], 0 if value is None else _f64(numpy_helper.to_array(value)).reshape(-1)[0]),
    "BatchNormalization": lambda x, s, b, m, v, epsilon=1e-5, momentum=0.9, **_: (
        (x - m.reshape(1, -1, 1, 1)) / np.sqrt(v.reshape(1, -1, 1, 1) + epsilon)
        * s.reshape(1, -1, 1, 1) + b.reshape(1, -1, 1, 1)),
}


_INPUT_ATTRS = {"Unsqueeze": ["axes"], "Squeeze": ["axes"], "Reshape": ["shape"],
                "Expand": ["shape"], "ReduceMean": ["axes"], "ReduceMax": ["axes"],
                "Slice": ["starts", "ends", "axes", "steps"]}


def eval_node(node, args):
    """Evaluates one standard-domain node on numpy arrays; returns a list of outputs."""
    if node.op_type == "Constant":
        return [numpy_helper.to_array(_attrs(node)["value"])]
    if node.domain not in ("", "ai.onnx") or node.op_type not in OPS:
        raise NotImplementedError(f"{node.domain or 'ai.onnx'}::{node.op_type}")
    a = _attrs(node)
    args = list(args)
    while args and args[-1] is None:
        args.pop()
    names = _INPUT_ATTRS.get(node.op_type)
    if names and len(args) > 1:
        a.update({k: v for k, v in zip(names, args[1:]) if v is not None})
        args = args[:1]
    out = OPS[node.op_type](*args, **a)
    return list(out) if isinstance(out, tuple) else [out]


class OnnxNumpy:
    """run({"images": ..., "qpos": ..., "task": ...}) -> {output name: array}."""

    def __init__(self, model, dabn_mode: str = "freeze", task_embedding=None):
        """task_embedding [E]: an unseen embedding routed through every DABN's MLP
        (route_* inputs) instead of the gamma/beta tables; stats stay the task's."""
        self.model = onnx.load(model) if isinstance(model, str) else model
        if dabn_mode not in ("freeze", "adapt"):
            raise ValueError(dabn_mode)
        self.dabn_mode = dabn_mode
        self.embedding = None if task_embedding is None else _f64(np.asarray(task_embedding))
        self.init = {t.name: _f64(numpy_helper.to_array(t)) for t in self.model.graph.initializer}

    def _dabn(self, node, x, task, rm_name, rv_name, gamma, beta, w1, b1, w2, b2):
        a = _attrs(node)
        k = int(task.reshape(-1)[0])
        if not 0 <= k < a["num_tasks"]:
            raise IndexError(f"DABN task {k} out of range")
        if self.embedding is not None:
            gb = w2 @ np.maximum(w1 @ self.embedding + b1, 0) + b2
            c = x.shape[1]
            gamma, beta = np.tile(gb[:c], (k + 1, 1)), np.tile(gb[c:], (k + 1, 1))
        eps, m = a["epsilon"], a["momentum"]
        rm, rv = self.init[rm_name], self.init[rv_name]
        if self.dabn_mode == "adapt":
            mean = x.mean(axis=(0, 2, 3))
            var = x.var(axis=(0, 2, 3))
            n = x.size // x.shape[1]
            rm[k] = (1 - m) * rm[k] + m * mean
            rv[k] = (1 - m) * rv[k] + m * var * n / (n - 1)
        else:
            mean, var = rm[k], rv[k]
        s = (1, -1, 1, 1)
        return (x - mean.reshape(s)) / np.sqrt(var.reshape(s) + eps) * gamma[k].reshape(s) \
            + beta[k].reshape(s)

    def run(self, feeds: dict) -> dict:
        env = dict(self.init)
        env.update({k: _f64(np.asarray(v)) for k, v in feeds.items()})
        for node in self.model.graph.node:
            args = [env[i] if i else None for i in node.input]
            if node.domain == "omniadapt" and node.op_type == "DABN":
                out = [self._dabn(node, args[0], args[1], node.input[2], node.input[3],
                                  *args[4:10])]
            else:
                out = [_f64(o) for o in eval_node(node, args)]
            env.update(zip(node.output, out))
        return {o.name: env[o.name] for o in self.model.graph.output}
