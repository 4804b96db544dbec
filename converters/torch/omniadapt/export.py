"""ONNX export (opset 17) with every DABN as one ``omniadapt::DABN`` node.

Graph inputs:  images uint8 [1, N, 3, H, W], qpos float [1, 13], task int64 [1]
Graph outputs: actions float [1, T, 13] (+ spatial_attention float [1, N, h, w])
The ``task`` input is the DABN table row; the runtime maps task names (metadata
``task_names``) to it. See dabn.DABN_ONNX_CONTRACT for the node.

``plain_bn_task=k`` exports the same model with standard BatchNormalization nodes
frozen at task k and no ``task`` input: the check for the DABN node's math.

  python3 -m omniadapt.export CKPT.pt OUT.onnx [--spatial-attention] [--plain-bn-task K]
"""

import argparse
import copy
import json
import sys
import warnings

import onnx
import torch
from torch import nn

from .config import IMAGENET_MEAN, IMAGENET_STD
from .dabn import DABN_ONNX_CONTRACT, ONNX_DOMAIN, ONNX_DOMAIN_VERSION, dabn_modules, \
    replace_dabn_with_batchnorm
from .model import OmniAdaptPolicy
from .onnx_passes import clean_graph

OPSET = 17
METADATA_VERSION = "1"
METADATA_KEYS = (
    "omniadapt_metadata_version", "producer", "variant", "config",
    "task_names", "task_embeddings", "num_tasks", "embedding_dim", "task_input",
    "camera_names", "num_views", "image_size", "image_input", "image_mean", "image_std",
    "state_dim", "action_dim", "chunk_size", "d_model", "nhead",
    "num_encoder_layers", "num_decoder_layers",
    "state_mean", "state_std", "action_mean", "action_std",
    "dabn", "dabn_epsilon", "dabn_momentum", "outputs", "feature_size",
)


def _floats(t) -> list:
    return [float(v) for v in torch.as_tensor(t).reshape(-1)]


class _DabnGraph(nn.Module):
    def __init__(self, model, attention):
        super().__init__()
        self.model, self.attention = model, attention

    def forward(self, images, qpos, task):
        return self.model(images, qpos, task=task, return_attention=self.attention)


class _PlainGraph(nn.Module):
    def __init__(self, model, attention):
        super().__init__()
        self.model, self.attention = model, attention

    def forward(self, images, qpos):
        return self.model(images, qpos, return_attention=self.attention)


def export_ready_copy(model: OmniAdaptPolicy, plain_bn_task: int = None) -> OmniAdaptPolicy:
    """Eval-mode deep copy: DABN gamma/beta tables filled, or plain BatchNorm for one task."""
    m = copy.deepcopy(model).eval()
    m.set_dabn_mode("freeze")
    if plain_bn_task is not None:
        emb = m.backbone.task_embeddings[plain_bn_task].detach()
        m.backbone = replace_dabn_with_batchnorm(m.backbone, plain_bn_task, emb)
    else:
        for d in dabn_modules(m):
            d.set_export_tables(m.backbone.task_embeddings.detach())
    return m


def metadata(model: OmniAdaptPolicy, outputs, plain_bn_task=None) -> dict:
    cfg = model.cfg
    s = json.dumps
    return {
        "omniadapt_metadata_version": METADATA_VERSION,
        "producer": "omniadapt-torch-reference",
        "variant": cfg.variant,
        "config": cfg.to_json(),
        "task_names": s(cfg.task_names),
        "task_embeddings": s([_floats(e) for e in model.backbone.task_embeddings.detach()]),
        "num_tasks": str(cfg.num_tasks),
        "embedding_dim": str(cfg.embedding_dim),
        "task_input": "task" if plain_bn_task is None else "",
        "camera_names": s(cfg.camera_names),
        "num_views": str(cfg.num_views),
        "image_size": s(list(cfg.image_size)),
        "image_input": "uint8 RGB [1, N, 3, H, W]; the graph computes (x/255 - image_mean) / image_std",
        "image_mean": s(list(IMAGENET_MEAN)),
        "image_std": s(list(IMAGENET_STD)),
        "state_dim": str(cfg.state_dim),
        "action_dim": str(cfg.action_dim),
        "chunk_size": str(cfg.chunk_size),
        "d_model": str(cfg.d_model),
        "nhead": str(cfg.nhead),
        "num_encoder_layers": str(cfg.num_encoder_layers if cfg.variant == "act" else 0),
        "num_decoder_layers": str(cfg.num_decoder_layers),
        "state_mean": s(_floats(model.state_mean)),
        "state_std": s(_floats(model.state_std)),
        "action_mean": s(_floats(model.action_mean)),
        "action_std": s(_floats(model.action_std)),
        "dabn": f"{ONNX_DOMAIN}::DABN" if plain_bn_task is None else f"BatchNormalization:task={plain_bn_task}",
        "dabn_epsilon": repr(float(cfg.bn_eps)),
        "dabn_momentum": repr(float(cfg.bn_momentum)),
        "outputs": s(outputs),
        "feature_size": s(list(cfg.feature_size)),
    }


def example_inputs(cfg, seed: int = 0):
    g = torch.Generator().manual_seed(seed)
    h, w = cfg.image_size
    images = torch.randint(0, 256, (1, cfg.num_views, 3, h, w), generator=g, dtype=torch.uint8)
    qpos = torch.randn(1, cfg.state_dim, generator=g)
    return images, qpos


def export_onnx(model: OmniAdaptPolicy, path: str, spatial_attention: bool = False,
                plain_bn_task: int = None, extra_metadata: dict = None) -> onnx.ModelProto:
    """Writes ``path`` and returns the checked ModelProto."""
    if spatial_attention and model.cbam.spatial is None:
        raise ValueError(f"attention {model.cfg.attention!r} has no spatial gate: export without --spatial-attention")
    m = export_ready_copy(model, plain_bn_task)
    images, qpos = example_inputs(m.cfg)
    outputs = ["actions"] + (["spatial_attention"] if spatial_attention else [])
    if plain_bn_task is None:
        graph, args, inputs = _DabnGraph(m, spatial_attention), \
            (images, qpos, torch.zeros(1, dtype=torch.long)), ["images", "qpos", "task"]
    else:
        graph, args, inputs = _PlainGraph(m, spatial_attention), (images, qpos), ["images", "qpos"]
    with warnings.catch_warnings(), torch.no_grad():
        warnings.simplefilter("ignore")
        custom = {ONNX_DOMAIN: ONNX_DOMAIN_VERSION} if plain_bn_task is None else None
        torch.onnx.export(graph, args, path, opset_version=OPSET, input_names=inputs,
                          output_names=outputs, do_constant_folding=True,
                          custom_opsets=custom)
    proto = clean_graph(onnx.load(path))
    meta = metadata(m, outputs, plain_bn_task)
    meta.update(extra_metadata or {})
    del proto.metadata_props[:]
    for k, v in meta.items():
        proto.metadata_props.add(key=k, value=v)
    proto.doc_string = "OmniAdapt policy. " + (DABN_ONNX_CONTRACT if plain_bn_task is None else "")
    onnx.checker.check_model(proto)
    onnx.save(proto, path)
    return proto


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("checkpoint")
    ap.add_argument("out")
    ap.add_argument("--spatial-attention", action="store_true", help="add the CBAM map output")
    ap.add_argument("--plain-bn-task", type=int, default=None)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    from .checkpoint import load_checkpoint
    model = load_checkpoint(args.checkpoint)
    proto = export_onnx(model, args.out, args.spatial_attention, args.plain_bn_task)
    from collections import Counter
    ops = Counter(n.op_type for n in proto.graph.node)
    print(f"wrote {args.out}: " + ", ".join(f"{k} {v}" for k, v in sorted(ops.items())))
    return 0


if __name__ == "__main__":
    sys.exit(main())
