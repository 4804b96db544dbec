#!/usr/bin/python3
"""Full-size parity of the OmniAdapt policy: PyTorch reference vs the runtime.

    /usr/bin/python3 tests/parity/full_size_parity.py OMNI_PARITY WORK_DIR
        [--sizes 240x320,480x640] [--variants act,hit] [--reference] [--threads N]

For each image size, exports the reference policy in the paper's configuration
(converters/torch full_config: 3 views, ResNet18 width 64, d_model 512, T = 50) with two
tasks given distinct state as in golden.reference_model, into WORK_DIR/HxW/ in the golden
layout (converters/torch/omniadapt/golden.py): both variants' ONNX files, the inputs, each
task's actions, an unseen embedding, 3 adapt-mode runs and a frozen run after them. Then
OMNI_PARITY (tests/parity/omni_parity_main.cpp) converts, runs and compares each variant:
max abs error <= 1e-4 * max(1, max |torch|). A directory whose stamp matches the
configuration and the reference code is reused. Exits 77 (skipped) without PyTorch.
"""
import argparse
import hashlib
import inspect
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
TORCH_DIR = os.path.normpath(os.path.join(HERE, "..", "..", "converters", "torch"))


def source_digest() -> str:
    """Of what the exported files depend on: the reference package and generate()."""
    h = hashlib.sha256((inspect.getsource(full_overrides) + inspect.getsource(generate)).encode())
    pkg = os.path.join(TORCH_DIR, "omniadapt")
    for name in sorted(os.listdir(pkg)):
        if name.endswith(".py"):
            h.update(name.encode())
            h.update(open(os.path.join(pkg, name), "rb").read())
    return h.hexdigest()


def full_overrides(image_size):
    """golden.reference_model starts from tiny_config: override it into full_config."""
    from omniadapt.config import full_config
    d = full_config().to_dict()
    for key in ("variant", "task_names", "dropout"):  # two tasks from tiny; no dropout at eval
        d.pop(key)
    d["image_size"] = list(image_size)
    return d


def generate(out: str, image_size, variants) -> None:
    import numpy as np
    import torch
    from omniadapt import golden
    from omniadapt.export import export_onnx

    torch.set_num_threads(2)
    os.makedirs(out, exist_ok=True)

    def save(name, array):
        np.save(os.path.join(out, name), np.ascontiguousarray(array))

    for i, variant in enumerate(variants):
        t0 = time.time()
        model = golden.reference_model(variant, **full_overrides(image_size))
        cfg = model.cfg
        images, qpos, adapt_images, unseen = golden.golden_inputs(cfg)
        export_onnx(model, os.path.join(out, f"{variant}.onnx"), spatial_attention=True)
        if i == 0:  # the inputs depend on the configuration's sizes only
            save("images.npy", images.numpy())
            save("qpos.npy", qpos.numpy())
            save("adapt_images.npy", adapt_images.numpy())
            save("unseen_embedding.npy", unseen.numpy())
        with torch.no_grad():
            for k in range(cfg.num_tasks):
                a, att = model(images, qpos, task=k, return_attention=True)
                save(f"{variant}_task{k}_actions.npy", a.numpy())
                save(f"{variant}_task{k}_spatial_attention.npy", att.numpy())
            save(f"{variant}_unseen_actions.npy", model(images, qpos, task=0, embedding=unseen).numpy())
            model.set_dabn_mode("adapt")
            seq = np.stack([model(adapt_images[s], qpos, task=0).numpy() for s in range(adapt_images.shape[0])])
            model.set_dabn_mode("freeze")
            save(f"{variant}_adapt_actions.npy", seq)
            save(f"{variant}_after_adapt_actions.npy", model(images, qpos, task=0).numpy())
        print(f"  exported {variant} {image_size[0]}x{image_size[1]}: "
              f"{os.path.getsize(os.path.join(out, variant + '.onnx'))} bytes ONNX, {time.time() - t0:.1f} s",
              flush=True)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("omni_parity")
    ap.add_argument("work")
    ap.add_argument("--sizes", default="240x320,480x640")
    ap.add_argument("--variants", default="act,hit")
    ap.add_argument("--reference", action="store_true", help="reference kernels only (slow)")
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    try:
        import numpy  # noqa: F401
        import onnx  # noqa: F401
        import torch  # noqa: F401
    except ImportError as e:
        print(f"SKIP: {e}")
        return 77
    sys.path.insert(0, TORCH_DIR)
    variants = args.variants.split(",")
    digest = source_digest()
    failed = False
    for size in args.sizes.split(","):
        h, w = (int(v) for v in size.split("x"))
        out = os.path.join(args.work, f"{h}x{w}")
        stamp_path = os.path.join(out, "stamp.json")
        stamp = {"digest": digest, "variants": variants, "image_size": [h, w]}
        fresh = os.path.exists(stamp_path) and json.load(open(stamp_path)) == stamp
        if not fresh:
            if os.path.exists(stamp_path):
                os.remove(stamp_path)
            generate(out, (h, w), variants)
            with open(stamp_path, "w") as f:
                json.dump(stamp, f)
        else:
            print(f"  reusing {out}")
        # The criterion is the actions'; spatial_attention's float32 noise comes near it.
        cmd = [args.omni_parity, out, *variants, "--threads", str(args.threads), "--attention-reported-only"]
        if args.reference:
            cmd.append("--reference")
        t0 = time.time()
        rc = subprocess.run(cmd).returncode
        print(f"  {size}: omni-parity {'passed' if rc == 0 else 'FAILED'} in {time.time() - t0:.1f} s", flush=True)
        failed = failed or rc != 0
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
