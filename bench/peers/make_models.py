#!/usr/bin/python3
"""Builds the peer-comparison models: ONNX (fed to every peer), torch weights (for the PyTorch
peer, which cannot load ONNX) and one fixed input set per model (.npy, fed to every peer).

  /usr/bin/python3 bench/peers/make_models.py [OUT_DIR]      (default build/peers/models)

Writes, for each model M in {resnet18, policy_240x320, policy_480x640}:
  M.onnx           the file every ONNX peer (ours via omni-convert, ORT, OpenCV DNN) reads
  M.pt             the torch weights the ONNX was exported from (resnet18: state_dict;
                   policy: an omniadapt checkpoint)
  M.inputs/NAME.npy  the inputs (one file per graph input)
  M.json           {"inputs": {name: file}, "outputs": [...], "kind": ...}
Nothing is downloaded: every weight is random with a fixed seed. Models already present are
kept (delete the folder to rebuild). The .omni files are made by compare.sh (omni-convert).
"""

import json
import os
import sys
import warnings

import numpy as np
import torch

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "converters", "torch"))

SEED = 0
POLICY_SIZES = {"policy_240x320": (240, 320), "policy_480x640": (480, 640)}


def save_inputs(out, name, arrays):
    d = os.path.join(out, name + ".inputs")
    os.makedirs(d, exist_ok=True)
    files = {}
    for k, v in arrays.items():
        path = os.path.join(d, k + ".npy")
        np.save(path, np.ascontiguousarray(v))
        files[k] = os.path.relpath(path, out)
    return files


def write_manifest(out, name, kind, inputs, outputs):
    with open(os.path.join(out, name + ".json"), "w") as f:
        json.dump({"kind": kind, "onnx": name + ".onnx", "torch": name + ".pt",
                   "inputs": inputs, "outputs": outputs}, f, indent=1)


def make_resnet18(out):
    import torchvision
    torch.manual_seed(SEED)
    model = torchvision.models.resnet18(weights=None).eval()
    # Random BN statistics, so the BN folding of every runtime is exercised by the numeric check.
    g = torch.Generator().manual_seed(SEED + 1)
    for m in model.modules():
        if isinstance(m, torch.nn.BatchNorm2d):
            m.running_mean.copy_(torch.randn(m.num_features, generator=g) * 0.1)
            m.running_var.copy_(torch.rand(m.num_features, generator=g) * 0.5 + 0.75)
    torch.save(model.state_dict(), os.path.join(out, "resnet18.pt"))
    x = torch.randn(1, 3, 224, 224, generator=torch.Generator().manual_seed(SEED + 2))
    with warnings.catch_warnings(), torch.no_grad():
        warnings.simplefilter("ignore")
        torch.onnx.export(model, (x,), os.path.join(out, "resnet18.onnx"), opset_version=17,
                          input_names=["input"], output_names=["logits"], do_constant_folding=True)
    write_manifest(out, "resnet18", "resnet18", save_inputs(out, "resnet18", {"input": x.numpy()}),
                   ["logits"])


def make_policy(out, name, image_size):
    from omniadapt.checkpoint import save_checkpoint
    from omniadapt.config import full_config
    from omniadapt.export import example_inputs, export_onnx
    from omniadapt.model import OmniAdaptPolicy
    torch.manual_seed(SEED)
    model = OmniAdaptPolicy(full_config(image_size=image_size)).eval()
    save_checkpoint(model, os.path.join(out, name + ".pt"))
    export_onnx(model, os.path.join(out, name + ".onnx"), plain_bn_task=0)
    images, qpos = example_inputs(model.cfg, seed=SEED + 2)
    inputs = save_inputs(out, name, {"images": images.numpy(), "qpos": qpos.numpy()})
    write_manifest(out, name, "policy", inputs, ["actions"])


def main(argv):
    out = os.path.abspath(argv[1] if len(argv) > 1 else os.path.join(ROOT, "build", "peers", "models"))
    only = set(argv[2].split(",")) if len(argv) > 2 else None
    os.makedirs(out, exist_ok=True)
    torch.set_num_threads(2)
    jobs = [("resnet18", lambda: make_resnet18(out))]
    jobs += [(n, (lambda n=n, s=s: make_policy(out, n, s))) for n, s in POLICY_SIZES.items()]
    for name, job in jobs:
        if only is not None and name not in only:
            continue
        if os.path.exists(os.path.join(out, name + ".json")):
            print(f"make_models: {name} present, kept")
            continue
        job()
        print(f"make_models: wrote {out}/{name}.onnx")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
