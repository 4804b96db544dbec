#!/usr/bin/python3
"""The peer comparison's driver (compare.sh installs and builds, then runs this).

For every model x thread count it runs `rounds` rounds; each round runs every peer once (R timed
runs after one warm-up, in a fresh process), the peer order rotated from round to round so that
slow drifts of a shared machine hit every peer alike. A peer's number is the median over its
rounds of the per-round medians. Before timing, each model is run once by every peer on the same
.npy inputs and the outputs are compared with ONNX Runtime's (max abs difference).
"""

import argparse
import contextlib
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
PEERS = ("ours", "ort", "torch", "opencv")
PEER_TITLES = {"ours": "ours", "ort": "ONNX Runtime", "torch": "PyTorch", "opencv": "OpenCV DNN"}
PRECISIONS = ("fp32", "bf16", "int8", "auto")  # ours below fp32: M.<precision>.omni (omni-convert --precision)


def ours_at(precision):
    """The peer name of ours on the model converted at `precision` ("ours" for fp32)."""
    return "ours" if precision == "fp32" else f"ours_{precision}"


def is_ours(peer):
    return peer == "ours" or peer.startswith("ours_")


def title(peer):
    return f"ours {peer[len('ours_'):]}" if peer.startswith("ours_") else PEER_TITLES[peer]


class Unsupported(Exception):
    pass


def short_reason(message):
    """OpenCV's importer error, reduced to the op it rejects."""
    op = re.search(r'of type "([^"]+)"', message)
    return f"OpenCV 4.6 rejects op {op.group(1)}" if op else message.splitlines()[0][:200]


def run(cmd, timeout):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    return p.returncode, p.stdout, p.stderr


def result_line(out):
    for line in reversed(out.splitlines()):
        if line.startswith("RESULT "):
            return json.loads(line[len("RESULT "):])
    return None


class Bench:
    def __init__(self, args):
        self.a = args
        self.time_cmd = shutil.which("time") and os.path.exists("/usr/bin/time")

    def manifest(self, model):
        with open(os.path.join(self.a.models_dir, model + ".json")) as f:
            return json.load(f)

    def input_flags(self, model):
        m = self.manifest(model)
        return [f"{k}={os.path.join(self.a.models_dir, v)}" for k, v in m["inputs"].items()]

    def command(self, peer, model, threads, runs, output_dir):
        # Every peer on the same cores, 0 ... threads - 1: the cores of a shared machine differ
        # (one ran resnet18 ~20% slower than the other here), and a one-thread peer left to
        # the scheduler lands on either.
        if self.a.pin and shutil.which("taskset") and threads <= (os.cpu_count() or 1):
            return ["taskset", "-c", f"0-{threads - 1}", *self.peer_command(peer, model, threads, runs, output_dir)]
        return self.peer_command(peer, model, threads, runs, output_dir)

    def peer_command(self, peer, model, threads, runs, output_dir):
        md = self.a.models_dir
        flags = []
        for spec in self.input_flags(model):
            flags += ["--input", spec]
        out = ["--output-dir", output_dir] if output_dir else []
        if is_ours(peer):
            suffix = "" if peer == "ours" else "." + peer[len("ours_"):]
            cmd = [self.a.omni_run, os.path.join(md, model + suffix + ".omni"), *flags, "--runs", str(runs),
                   "--threads", str(threads), "--json", *out]
            # Our process's peak RSS (mmapped weights that were touched included), for the memory table.
            return ["/usr/bin/time", "-f", "MAXRSS_KB %M", *cmd] if self.time_cmd else cmd
        if peer == "ort":
            return ["node", os.path.join(HERE, "ort_bench.js"), os.path.join(md, model + ".onnx"), *flags,
                    "--threads", str(threads), "--runs", str(runs), "--ort-dir", self.a.ort_dir, *out]
        if peer == "torch":
            return ["/usr/bin/python3", os.path.join(HERE, "torch_bench.py"), md, model, "--threads", str(threads),
                    "--runs", str(runs), *out]
        if peer == "opencv":
            name = self.manifest(model)["outputs"][0]
            return [self.a.opencv_bench, os.path.join(md, model + ".onnx"), *flags, "--threads", str(threads),
                    "--runs", str(runs), "--output-name", name, *out]
        raise ValueError(peer)

    def measure(self, peer, model, threads, runs, output_dir=""):
        """{'median_ms', 'memory_bytes', ...} or raises Unsupported."""
        if peer == "opencv" and not self.a.opencv_bench:
            raise Unsupported("opencv_dnn_bench not built (OpenCV dnn not found)")
        rc, out, err = run(self.command(peer, model, threads, runs, output_dir), self.a.timeout)
        if peer == "opencv" and rc == 3:
            raise Unsupported(short_reason(out[out.find("UNSUPPORTED"):]))
        if rc != 0:
            raise RuntimeError(f"{peer} failed on {model} (exit {rc}):\n{out[-2000:]}\n{err[-2000:]}")
        if is_ours(peer):
            try:
                result = json.loads(out.strip().splitlines()[-1])  # omni-run --json: one line
            except (IndexError, ValueError):
                raise RuntimeError(f"omni-run printed no JSON result line:\n{out}")
            rss = re.search(r"MAXRSS_KB (\d+)", err)
            return {"median_ms": result["latency_ms"]["median"], "min_ms": result["latency_ms"]["min"],
                    "arena_bytes": result["arena_bytes"], "peak_rss_bytes": int(rss.group(1)) * 1024 if rss else None}
        r = result_line(out)
        if r is None:
            raise RuntimeError(f"{peer}: no RESULT line:\n{out[-2000:]}")
        return r

    # --- numerical check --------------------------------------------------------------------
    def check(self, model, peers):
        name = self.manifest(model)["outputs"][0]
        rows = {}
        with tempfile.TemporaryDirectory() as tmp:
            outputs = {}
            for peer in peers:
                d = os.path.join(tmp, peer)
                try:
                    self.measure(peer, model, 1, 1, output_dir=d)
                except Unsupported as e:
                    rows[peer] = {"status": str(e)}
                    continue
                outputs[peer] = np.load(os.path.join(d, name + ".npy"))
            if "ort" not in outputs:
                return {"output": name, "reference": None, "peers": rows}
            ref = outputs["ort"]
            torch_ref = outputs.get("torch")
            for peer, o in outputs.items():
                if peer == "ort":
                    continue
                if o.shape != ref.shape:
                    rows[peer] = {"status": f"shape {list(o.shape)} != ORT's {list(ref.shape)}"}
                else:
                    rows[peer] = {"max_abs_diff": float(np.abs(o.astype(np.float64) - ref).max()),
                                  "max_abs_ref": float(np.abs(ref).max())}
                    if torch_ref is not None and is_ours(peer) and torch_ref.shape == o.shape:
                        rows[peer]["max_abs_diff_torch"] = float(np.abs(o.astype(np.float64) - torch_ref).max())
                        rows[peer]["max_abs_torch"] = float(np.abs(torch_ref).max())
        return {"output": name, "reference": "ort", "peers": rows}

    # --- timing -----------------------------------------------------------------------------
    def time_model(self, model, threads, peers):
        rounds = {p: [] for p in peers}
        unsupported = {}
        for r in range(self.a.rounds):
            order = peers[r % len(peers):] + peers[:r % len(peers)]
            for peer in order:
                if peer in unsupported:
                    continue
                runs = min(self.a.runs, self.a.torch_runs) if peer == "torch" and model != "resnet18" else self.a.runs
                try:
                    res = self.measure(peer, model, threads, runs)
                except Unsupported as e:
                    unsupported[peer] = str(e)
                    continue
                rounds[peer].append(res)
                print(f"  {model} t={threads} round {r + 1}: {peer:6s} {res['median_ms']:10.3f} ms", flush=True)
        summary = {}
        for peer in peers:
            if peer in unsupported:
                summary[peer] = {"unsupported": unsupported[peer]}
                continue
            rs = rounds[peer]
            s = {"median_ms": statistics.median(x["median_ms"] for x in rs),
                 "min_ms": min(x["min_ms"] for x in rs),
                 "round_medians_ms": [x["median_ms"] for x in rs], "runs": rs[0].get("runs", self.a.runs)}
            for key in ("arena_bytes", "peak_rss_bytes", "rss_increase_bytes", "version"):
                vals = [x[key] for x in rs if x.get(key) is not None]
                if vals:
                    s[key] = vals[0] if key == "version" else max(vals)
            summary[peer] = s
        return summary


def latency_table(results, peers, key):
    peers = [p for p in peers if not p.startswith("ours_")]  # the precision table has those
    others = [p for p in peers if p != "ours"]
    head = ["model", "threads"] + [PEER_TITLES[p] + " ms" for p in peers] + \
           [f"ours/{PEER_TITLES[p]}" for p in others if "ours" in peers]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in results["timings"]:
        s = row["peers"]
        cells = [row["model"], str(row["threads"])] + [f"{s[p][key]:.1f}" if key in s[p] else "N/A" for p in peers]
        if "ours" in peers:
            for p in others:
                ok = key in s[p] and key in s["ours"]
                cells.append(f"{s['ours'][key] / s[p][key]:.2f}" if ok else "N/A")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def precision_table(results, peers):
    """Ours at each precision against ONNX Runtime's float32, with the output error against the
    float32 PyTorch reference (ONNX Runtime's where PyTorch did not run)."""
    ours = [p for p in peers if is_ours(p)]
    if len(ours) < 2:
        return ""
    lines = ["| model | threads | precision | ours ms | ONNX Runtime fp32 ms | ours/ORT | max abs error vs fp32 "
             "reference | bound 1e-2 x max(1, max \\|ref\\|) |", "|---|---|---|---|---|---|---|---|"]
    for row in results["timings"]:
        s, check = row["peers"], results["checks"].get(row["model"], {}).get("peers", {})
        ort = s.get("ort", {}).get("median_ms")
        for p in ours:
            ms = s[p].get("median_ms")
            c = check.get(p, {})
            torch = "max_abs_diff_torch" in c
            err = c.get("max_abs_diff_torch" if torch else "max_abs_diff")
            ref = c.get("max_abs_torch" if torch else "max_abs_ref")
            lines.append(f"| {row['model']} | {row['threads']} | {p[len('ours_'):] if p != 'ours' else 'fp32'} | "
                         f"{ms:.1f} | " + (f"{ort:.1f} | {ms / ort:.2f}" if ort and ms else "N/A | N/A") + " | " +
                         (f"{err:.3g} ({'PyTorch' if torch else 'ORT'})" if err is not None else "-") + " | " +
                         (f"{1e-2 * max(1.0, ref):.3g}" if ref is not None else "-") + " |")
    return "\n".join(lines)


def mib(b):
    return f"{b / 2**20:.1f}" if b is not None else "-"


def tables(results, peers):
    notes = []
    for row in results["timings"]:
        for p in peers:
            if "unsupported" in row["peers"][p]:
                note = f"{title(p)} on {row['model']}: N/A, {short_reason(row['peers'][p]['unsupported'])}"
                if note not in notes:
                    notes.append(note)
    timing = latency_table(results, peers, "median_ms") + ("\n\n" + "\n".join("- " + n for n in notes) if notes else "")
    best = latency_table(results, peers, "min_ms")

    mem = ["| model | threads | ours arena MiB | ours peak RSS MiB | ORT peak RSS increase MiB | arena/ORT |",
           "|---|---|---|---|---|---|"]
    for row in results["timings"]:
        o, t = row["peers"].get("ours", {}), row["peers"].get("ort", {})
        arena, inc = o.get("arena_bytes"), t.get("rss_increase_bytes")
        mem.append(f"| {row['model']} | {row['threads']} | {mib(arena)} | {mib(o.get('peak_rss_bytes'))} | {mib(inc)} | "
                   f"{arena / inc:.3f} |" if arena and inc else
                   f"| {row['model']} | {row['threads']} | {mib(arena)} | {mib(o.get('peak_rss_bytes'))} | {mib(inc)} | - |")

    chk = ["| model | output | peer | max abs diff vs ORT | max abs ORT output |", "|---|---|---|---|---|"]
    for model, c in results["checks"].items():
        for p, r in c["peers"].items():
            if "max_abs_diff" in r:
                chk.append(f"| {model} | {c['output']} | {title(p)} | {r['max_abs_diff']:.3g} | {r['max_abs_ref']:.3g} |")
            else:
                chk.append(f"| {model} | {c['output']} | {title(p)} | {short_reason(r['status'])} | |")
    return timing, best, "\n".join(mem), "\n".join(chk)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--from-json", default="", help="only re-render the tables of an earlier results.json")
    ap.add_argument("--models-dir", default="")
    ap.add_argument("--models", default="resnet18 policy_240x320 policy_480x640")
    ap.add_argument("--threads", default="1 2")
    ap.add_argument("--peers", default=" ".join(PEERS))
    ap.add_argument("--precisions", default="fp32",
                    help="ours at these precisions, from " + " ".join(PRECISIONS) + " (M.<precision>.omni below fp32)")
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--torch-runs", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--no-check", action="store_true")
    ap.add_argument("--no-pin", dest="pin", action="store_false", help="leave the peers to the scheduler (no taskset)")
    ap.add_argument("--busy", type=int, default=0,
                    help="keep N busy-looping processes running while timing (a busy machine; unpinned)")
    ap.add_argument("--omni-run", default="")
    ap.add_argument("--opencv-bench", default="")
    ap.add_argument("--ort-dir", default="")
    ap.add_argument("--out", default="")
    ap.add_argument("--timeout", type=int, default=1800)
    args = ap.parse_args(argv)
    peers = [p for p in args.peers.split() if p in PEERS]
    bad = [p for p in args.peers.split() if p not in PEERS]
    if bad:
        ap.error(f"unknown peers {bad}; known: {' '.join(PEERS)}")
    bad = [p for p in args.precisions.split() if p not in PRECISIONS]
    if bad:
        ap.error(f"unknown precisions {bad}; known: {' '.join(PRECISIONS)}")
    if "ours" in peers:
        at = peers.index("ours") + 1
        peers[at:at] = [ours_at(p) for p in args.precisions.split() if p != "fp32"]
    if args.from_json:
        with open(args.from_json) as f:
            results = json.load(f)
        print(render(results, results["settings"]["peers"]))
        return 0
    if not (args.models_dir and args.omni_run and args.ort_dir and args.out):
        ap.error("--models-dir, --omni-run, --ort-dir and --out are needed")
    b = Bench(args)
    models, threads = args.models.split(), [int(t) for t in args.threads.split()]
    results = {"machine": {"cpu": cpu_name(), "cores": os.cpu_count(), "loadavg_start": os.getloadavg()[0]},
               "environment": {k: os.environ[k] for k in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT", "OMP_PROC_BIND")
                               if k in os.environ},
               "settings": {"runs": args.runs, "torch_runs_policy": args.torch_runs, "rounds": args.rounds, "pinned": args.pin,
                            "busy": args.busy, "threads": threads, "peers": peers},
               "checks": {}, "timings": []}
    if not args.no_check:
        for model in models:
            print(f"check {model}: every peer's output vs ONNX Runtime's on the same inputs", flush=True)
            results["checks"][model] = b.check(model, peers)
            for p, r in results["checks"][model]["peers"].items():
                print(f"  {p:6s} " + (f"max abs diff {r['max_abs_diff']:.3g} (max |ORT| {r['max_abs_ref']:.3g})"
                                     if "max_abs_diff" in r else r["status"]), flush=True)
    with busy_processes(args.busy):
        for model in models:
            for t in threads:
                results["timings"].append({"model": model, "threads": t, "peers": b.time_model(model, t, peers)})
    results["machine"]["loadavg_end"] = os.getloadavg()[0]
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "results.json"), "w") as f:
        json.dump(results, f, indent=1)
    md = render(results, peers)
    with open(os.path.join(args.out, "table.md"), "w") as f:
        f.write(md)
    print("\n" + md)
    print(f"wrote {args.out}/table.md and {args.out}/results.json")
    return 0


@contextlib.contextmanager
def busy_processes(count):
    """`count` processes that spin on a core each until the block ends: a busy machine."""
    procs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(count)]
    try:
        yield
    finally:
        for p in procs:
            p.kill()
            p.wait()


def render(results, peers):
    timing, best, mem, chk = tables(results, peers)
    precision = precision_table(results, peers)
    st = results["settings"]
    env = " ".join(f"{k}={v}" for k, v in results["environment"].items()) or "none"
    torch_note = f" (PyTorch on the policy: {st['torch_runs_policy']})" if "torch" in peers else ""
    md = (f"Machine: {results['machine']['cpu']}, {results['machine']['cores']} cores, load average "
          f"{results['machine']['loadavg_start']:.1f} at start, {results['machine']['loadavg_end']:.1f} at end; "
          f"OpenMP environment: {env}. Median of {st['rounds']} "
          f"alternating rounds, each the median of {st['runs']} runs"
          f"{torch_note}; " + ("every peer pinned to cores 0 ... threads - 1 (taskset) where it can be"
                               if st.get("pinned", True) else "no pinning (--no-pin)") +
          (f"; {st['busy']} busy-looping process(es) running beside the peers while timed (--busy)"
           if st.get("busy") else "") + ".\n\n"
          f"### Latency (median ms)\n\n{timing}\n\n### Best run (min ms over all rounds; less sensitive to a busy machine)\n\n"
          f"{best}\n\n" + (f"### Precision\n\n{precision}\n\n" if precision else "") +
          f"### Memory\n\n{mem}\n\n### Correctness\n\n{chk}\n")
    return md


def cpu_name():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown"


if __name__ == "__main__":
    sys.exit(main())
