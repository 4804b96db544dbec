#!/usr/bin/python3
"""A lower precision's accuracy against float32, both through our runtime, on random inputs.

usage: PYTHONPATH=build/python bench/peers/precision_accuracy.py MODEL.omni [--precision bf16]
           [--inputs 100] [--seed 0] [--threads 1] [--json]

For every input of the model, each trial draws standard normal values (float inputs; integer
inputs are left as the session holds them). Per output it prints the largest and mean
absolute error against float32 and the largest error over max(1, max |float32 output|) (the
bound of issue 14 is 1e-2 of that); for an output of one row of scores ([1, C] or [C]), the
trials whose top-1 class differs. Exit status 0 when every trial ran.
"""

import argparse
import json
import sys

import numpy as np


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("model")
    ap.add_argument("--precision", default="bf16", help="the precision to measure (default bf16)")
    ap.add_argument("--inputs", type=int, default=100, help="random trials (default 100)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--json", action="store_true", help="print the result as one JSON line")
    args = ap.parse_args(argv)
    try:
        import omni
    except ImportError:
        ap.error("the omni package is not importable: PYTHONPATH=build/python (built by the omni_python target)")

    reference = omni.Session(args.model, threads=args.threads, precision="fp32")
    lowered = omni.Session(args.model, threads=args.threads, precision=args.precision)
    rng = np.random.default_rng(args.seed)
    float_inputs = [i for i in reference.inputs if np.issubdtype(np.dtype(i.dtype), np.floating)]
    stats = {o.name: {"max_abs_error": 0.0, "sum_abs_error": 0.0, "count": 0, "max_relative_to_bound": 0.0,
                      "top1_changed": 0 if len([d for d in o.shape if d != 1]) == 1 else None}
             for o in reference.outputs}
    for trial in range(args.inputs):
        feeds = {i.name: rng.standard_normal(i.shape).astype(i.dtype) for i in float_inputs}
        want, got = reference.run(feeds), lowered.run(feeds)
        for name, s in stats.items():
            a, b = want[name].astype(np.float64), got[name].astype(np.float64)
            err = np.abs(a - b)
            s["max_abs_error"] = max(s["max_abs_error"], float(err.max(initial=0.0)))
            s["sum_abs_error"] += float(err.sum())
            s["count"] += err.size
            s["max_relative_to_bound"] = max(s["max_relative_to_bound"],
                                             float(err.max(initial=0.0)) / max(1.0, float(np.abs(a).max(initial=0.0))))
            if s["top1_changed"] is not None:
                s["top1_changed"] += int(np.argmax(a) != np.argmax(b))
        if not args.json and (trial + 1) % 10 == 0:
            print(f"  {trial + 1}/{args.inputs} trials", file=sys.stderr, flush=True)
    result = {"model": args.model, "precision": args.precision, "trials": args.inputs, "seed": args.seed,
              "outputs": {name: {"max_abs_error": s["max_abs_error"],
                                 "mean_abs_error": s["sum_abs_error"] / max(1, s["count"]),
                                 "max_error_over_max1_reference": s["max_relative_to_bound"],
                                 "top1_changed": s["top1_changed"]} for name, s in stats.items()}}
    if args.json:
        print(json.dumps(result))
        return 0
    print(f"{args.model}: {args.precision} against fp32 on {args.inputs} random inputs (seed {args.seed})")
    for name, o in result["outputs"].items():
        top1 = "" if o["top1_changed"] is None else f", top-1 changed in {o['top1_changed']} of {args.inputs}"
        print(f"  {name}: max |error| {o['max_abs_error']:.4g}, mean {o['mean_abs_error']:.3g}, "
              f"max / max(1, max |fp32|) {o['max_error_over_max1_reference']:.4g} (bound 0.01){top1}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
