#!/usr/bin/python3
"""PyTorch peer (Debian's python3-torch). PyTorch cannot load ONNX, so this runs the torch module
the ONNX file was exported from, with the same weights (M.pt from make_models.py) and the same
.npy inputs, in eval mode under torch.inference_mode. Prints a last line "RESULT {json}".

  /usr/bin/python3 bench/peers/torch_bench.py MODELS_DIR NAME [--threads N] [--runs R]
                   [--warmup W] [--output-dir DIR]
"""

import argparse
import json
import os
import resource
import sys
import time
import warnings

import numpy as np
import torch

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "converters", "torch"))


def build(models, name, manifest):
    """The module exported to NAME.onnx and its positional inputs' names."""
    if manifest["kind"] == "resnet18":
        import torchvision
        model = torchvision.models.resnet18(weights=None)
        model.load_state_dict(torch.load(os.path.join(models, manifest["torch"])))
        return model.eval(), ["input"]
    from omniadapt.checkpoint import load_checkpoint
    from omniadapt.export import _PlainGraph, export_ready_copy
    # export_ready_copy(.., plain_bn_task=0) + _PlainGraph is exactly what export_onnx traced.
    policy = export_ready_copy(load_checkpoint(os.path.join(models, manifest["torch"])), 0)
    return _PlainGraph(policy, False).eval(), ["images", "qpos"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("models")
    ap.add_argument("name")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--warmup", type=int, default=1)
    ap.add_argument("--output-dir", default="")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    torch.set_num_interop_threads(1)
    with open(os.path.join(args.models, args.name + ".json")) as f:
        manifest = json.load(f)
    inputs = {k: torch.from_numpy(np.load(os.path.join(args.models, v))) for k, v in manifest["inputs"].items()}
    rss_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    model, order = build(args.models, args.name, manifest)
    feeds = [inputs[k] for k in order]
    times = []
    with torch.inference_mode(), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for _ in range(args.warmup):
            out = model(*feeds)
        for _ in range(args.runs):
            t0 = time.perf_counter()
            out = model(*feeds)
            times.append((time.perf_counter() - t0) * 1e3)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    if args.output_dir:
        os.makedirs(args.output_dir, exist_ok=True)
        np.save(os.path.join(args.output_dir, manifest["outputs"][0] + ".npy"), out.numpy())
    times.sort()
    result = {"peer": "pytorch", "version": torch.__version__, "threads": args.threads, "runs": args.runs,
              "median_ms": times[(len(times) - 1) // 2], "min_ms": times[0],
              "peak_rss_bytes": peak, "rss_increase_bytes": peak - rss_before}
    print(f"pytorch {torch.__version__}: {args.name} ({args.threads} threads)")
    print(f"latency over {args.runs} runs: median {result['median_ms']:.3f} ms, min {result['min_ms']:.3f} ms")
    print("RESULT " + json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
