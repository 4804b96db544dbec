#!/usr/bin/python3
"""End-to-end check: PyTorch -> ONNX -> omni-convert -> omni-run, compared with PyTorch.

    /usr/bin/python3 tests/e2e/check_torch_models.py BIN_DIR WORK_DIR

Exports the models of export_torch_models.py into WORK_DIR, converts each with
BIN_DIR/omni-convert (printing its --report), runs it with BIN_DIR/omni-run on the same
inputs and requires max |ours - torch| <= 1e-4 * max(1, max |torch|). Then every model and
the committed OminiAdapt policies (tests/golden/omniadapt_tiny, both decoders) run at 1, 2, 3
and 4 threads: the outputs must be bitwise identical. Exits 77 (skipped) when PyTorch is not
installed.
"""
import glob
import os
import subprocess
import sys

TOLERANCE = 1e-4
THREADS = (1, 2, 3, 4)
GOLDEN = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "golden", "omniadapt_tiny")


def run_model(bin_dir, omni_path, inputs, out_dir, threads, extra=()):
    subprocess.run([os.path.join(bin_dir, "omni-run"), omni_path, *inputs, "--runs", "1", "--threads", str(threads),
                    "--output-dir", out_dir, *extra], check=True, stdout=subprocess.DEVNULL)


def threads_agree(bin_dir, omni_path, inputs, out_dir, extra=()):
    """Runs at every count of THREADS; the output files must be byte-identical. The problem, or ''."""
    outputs = {}
    for n in THREADS:
        d = f"{out_dir}.threads{n}"
        run_model(bin_dir, omni_path, inputs, d, n, extra)
        outputs[n] = {f: open(os.path.join(d, f), "rb").read() for f in sorted(os.listdir(d))}
    differ = [n for n in THREADS if outputs[n] != outputs[THREADS[0]]]
    return f"outputs at {differ} threads differ from {THREADS[0]} thread" if differ else ""


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    bin_dir, work = sys.argv[1], sys.argv[2]
    try:
        import numpy as np
        import torch  # noqa: F401  (only to know whether the export can run)
    except ImportError as e:
        print(f"SKIP: {e}")
        return 77
    os.makedirs(work, exist_ok=True)
    here = os.path.dirname(os.path.abspath(__file__))
    subprocess.run([sys.executable, os.path.join(here, "export_torch_models.py"), work], check=True)

    failures = checked = 0
    for onnx_path in sorted(glob.glob(os.path.join(work, "*.onnx"))):
        name = os.path.basename(onnx_path)[: -len(".onnx")]
        checked += 1
        omni_path = os.path.join(work, name + ".omni")
        out_dir = os.path.join(work, name + ".outputs")
        subprocess.run([os.path.join(bin_dir, "omni-convert"), onnx_path, "-o", omni_path, "--report"], check=True)
        inputs = []
        prefix = os.path.join(work, name + ".input_")
        for npy in sorted(glob.glob(prefix + "*.npy")):
            inputs += ["--input", f"{npy[len(prefix):-len('.npy')]}={npy}"]
        run_model(bin_dir, omni_path, inputs, out_dir, 1)
        expected = np.load(os.path.join(work, name + ".expected_output.npy"))
        actual = np.load(os.path.join(out_dir, "output.npy"))
        if actual.shape != expected.shape:
            print(f"FAIL {name}: shape {actual.shape} != {expected.shape}")
            failures += 1
            continue
        err = float(np.max(np.abs(actual.astype(np.float64) - expected)))
        bound = TOLERANCE * max(1.0, float(np.max(np.abs(expected))))
        verdict = "PASS" if err <= bound else "FAIL"
        print(f"{verdict} {name}: max abs error {err:.3g} (bound {bound:.3g}), output {expected.shape}")
        problem = threads_agree(bin_dir, omni_path, inputs, out_dir)
        failures += verdict == "FAIL" or bool(problem)
        print(f"{'FAIL' if problem else 'PASS'} {name} at {THREADS} threads: {problem or 'bitwise identical'}")

    for variant in ("act", "hit"):
        checked += 1
        omni_path = os.path.join(work, f"omniadapt_{variant}.omni")
        subprocess.run([os.path.join(bin_dir, "omni-convert"), os.path.join(GOLDEN, f"{variant}.onnx"), "-o", omni_path],
                       check=True, stdout=subprocess.DEVNULL)
        inputs = ["--input", f"images={os.path.join(GOLDEN, 'images.npy')}",
                  "--input", f"qpos={os.path.join(GOLDEN, 'qpos.npy')}"]
        problem = threads_agree(bin_dir, omni_path, inputs, os.path.join(work, f"omniadapt_{variant}.outputs"),
                                ("--task", "task_b"))
        failures += bool(problem)
        print(f"{'FAIL' if problem else 'PASS'} omniadapt {variant} policy at {THREADS} threads: "
              f"{problem or 'bitwise identical'}")
    print(f"{checked - failures} passed, {failures} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
