"""Post-export clean-up of the ONNX graph (all shapes are static in our exports).

torch 1.13 cannot infer the output shape of the custom DABN node, so it leaves
Shape -> Gather -> Unsqueeze -> Concat -> Reshape arithmetic downstream, and it
deduplicates equal initializers into Identity nodes. ``clean_graph`` folds the
arithmetic into constants (shapes from onnx shape inference, DABN treated as
shape-preserving), rewires Identity-of-initializer, drops dead nodes and writes
the static shapes of the graph outputs.
"""

import numpy as np
import onnx
from onnx import numpy_helper

from .onnx_numpy import eval_node

_FOLDABLE = {"Gather", "Unsqueeze", "Squeeze", "Concat", "Slice", "Cast", "Add", "Sub",
             "Mul", "Div", "Equal", "Where", "ConstantOfShape", "Reshape", "Expand",
             "Identity", "Constant"}
_MAX_FOLD = 64  # elements: only shape arithmetic is folded, never weights


def _small(t) -> bool:
    n = 1
    for d in t.dims:
        n *= d
    return n <= _MAX_FOLD


def _static_shapes(model):
    """Static shapes of every value, DABN treated as Identity. Runs on a weightless
    copy: large initializers become typed graph inputs."""
    m = onnx.ModelProto()
    m.ir_version = model.ir_version
    m.opset_import.extend(model.opset_import)
    g = m.graph
    g.node.extend(model.graph.node)
    g.input.extend(model.graph.input)
    g.output.extend(model.graph.output)
    for t in model.graph.initializer:
        if _small(t):
            g.initializer.append(t)
        else:
            g.input.append(onnx.helper.make_tensor_value_info(t.name, t.data_type, list(t.dims)))
    for n in g.node:
        if n.domain == "omniadapt":
            del n.input[1:]
            del n.attribute[:]
            n.op_type, n.domain = "Identity", ""
    m = onnx.shape_inference.infer_shapes(m)
    shapes = {}
    for v in list(m.graph.value_info) + list(m.graph.input) + list(m.graph.output):
        dims = v.type.tensor_type.shape.dim
        if v.type.tensor_type.HasField("shape") and all(d.HasField("dim_value") for d in dims):
            shapes[v.name] = [d.dim_value for d in dims]
    return shapes


def _fold_once(model) -> bool:
    g = model.graph
    shapes = _static_shapes(model)
    const = {t.name: numpy_helper.to_array(t) for t in g.initializer if _small(t)}
    folded, keep = {}, []
    for n in g.node:
        value = None
        if n.op_type == "Shape" and n.domain == "" and n.input[0] in shapes and not n.attribute:
            value = [np.array(shapes[n.input[0]], dtype=np.int64)]
        elif n.domain == "" and n.op_type in _FOLDABLE and all(i in const for i in n.input if i):
            try:
                value = eval_node(n, [const[i] if i else None for i in n.input])
            except NotImplementedError:
                value = None
            if value and any(v.dtype.kind not in "iub" or v.size > _MAX_FOLD for v in value):
                value = None
        if value is None:
            keep.append(n)
            continue
        for name, v in zip(n.output, value):
            const[name] = folded[name] = np.asarray(v)
    if not folded:
        return False
    del g.node[:]
    g.node.extend(keep)
    for name, v in folded.items():
        g.initializer.append(numpy_helper.from_array(v, name))
    return True


def _rewire_identities(model) -> bool:
    g = model.graph
    inits = {t.name for t in g.initializer}
    outputs = {o.name for o in g.output}
    alias = {n.output[0]: n.input[0] for n in g.node
             if n.op_type == "Identity" and n.input[0] in inits and n.output[0] not in outputs}
    if not alias:
        return False
    keep = [n for n in g.node if n.output[0] not in alias or n.op_type != "Identity"]
    for n in keep:
        for i, name in enumerate(n.input):
            if name in alias:
                n.input[i] = alias[name]
    del g.node[:]
    g.node.extend(keep)
    return True


def _remove_dead(model) -> None:
    g = model.graph
    live = {o.name for o in g.output}
    keep = []
    for n in reversed(list(g.node)):
        if any(o in live for o in n.output):
            keep.append(n)
            live.update(i for i in n.input if i)
    keep.reverse()
    del g.node[:]
    g.node.extend(keep)
    inits = [t for t in g.initializer if t.name in live]
    del g.initializer[:]
    g.initializer.extend(inits)


def _static_outputs(model) -> None:
    shapes = _static_shapes(model)
    for o in model.graph.output:
        if o.name in shapes:
            shape = o.type.tensor_type.shape
            del shape.dim[:]
            for d in shapes[o.name]:
                shape.dim.add().dim_value = d


def clean_graph(model: onnx.ModelProto) -> onnx.ModelProto:
    _rewire_identities(model)
    while _fold_once(model):
        _remove_dead(model)
    _remove_dead(model)
    _static_outputs(model)
    return model
