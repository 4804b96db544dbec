#!/usr/bin/python3
"""Soak run: `omni-robot run` on the fake Realman arm, Inspire hand and network camera
(omni-fake-devices), with a device fault every few seconds, for MINUTES. Reports the app's resident memory over
time (its growth after warm-up), the loop's deadline misses, and a table of every fault:
whether it made the loop hold and whether the loop recovered (moving again, reconnected
where the link was lost) before the next one. Run through scripts/soak.sh.

  scripts/soak.sh [MINUTES] [--fault-every S] [--model FILE] [--output-dir DIR]
  scripts/soak.sh 0.2 --fault-every 0 --cpu-hog --realtime-priority 10   # the real-time check

The faults cycle through what the fakes can do: the arm's TCP link dropped, stalled
(silent), speaking garbage and writing each reply in two TCP segments; the hand silent, one
corrupted reply, replies split in two writes, and line noise between frames; the wrist
camera (an MJPEG stream, source "stream", in place of the synthetic wrist view) stalled and
dropped. A stall, garbage, silence and noise last until the matching "resume"/"normal" a
third of a period later, which leaves the loop the rest of the period (reconnect backoff
included) to recover. The camera faults come early in the cycle, so a one-minute run has
both. The policy: --model, else the demo's
(build/demo/omniadapt_demo.omni), else a throwaway one trained for a few steps here (its
actions do not matter; the loop's work does).

The real-time check: --cpu-hog runs one busy process per CPU (normal priority) beside the
app, --realtime-priority N gives the loop threads SCHED_FIFO (command at N, capture N-1,
policy and its runtime workers N-2): the command thread's deadline misses are the measure.

Writes OUT/soak.json (RSS samples, fault table, the run's metrics.json counters) and the
run's own outputs under OUT/run. Exit 1 when a fault did not end in a recovery.
"""

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import threading
import time

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
PYTHON = "/usr/bin/python3"
CONFIG = os.path.join(ROOT, "apps", "robot", "configs", "realman_inspire_fake.yaml")
# (fault, the command that ends it, or None when it ends by itself)
FAULTS = [("drop", None), ("camera-stall", "camera-resume"), ("stall", "resume"), ("silent", "normal"),
          ("garbage", "resume"), ("camera-drop", None), ("corrupt", None), ("split", "normal"),
          ("split-arm", "resume"), ("noise", "normal")]
PROGRESS = re.compile(r"^\s*([\d.]+) s\s+commands (\d+)\s+holds (\d+)\s+link losses (\d+)\s+reconnects (\d+)")


def log(msg):
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", flush=True)


def throwaway_model(bin_dir, work):
    """A policy for the sim cameras: 2 recorded episodes, 20 training steps."""
    log("no policy given and no demo policy: training a throwaway one (20 steps)")
    episodes = os.path.join(work, "episodes")
    subprocess.run([os.path.join(bin_dir, "omni-robot"), "record", "--config", os.path.join(ROOT, "apps/robot/configs/sim.yaml"),
                    "--set", "loop.clock=simulated", "--set", "record.episodes=2", "--output-dir", episodes, "--quiet"],
                   check=True)
    torch_dir = os.path.join(ROOT, "converters", "torch")
    ckpt, onnx, model = (os.path.join(work, "policy" + ext) for ext in (".pt", ".onnx", ".omni"))
    subprocess.run([PYTHON, "-m", "omniadapt.train", "--task", f"pick={episodes}", "--config", "tiny",
                    "--cameras", "cam_high,cam_chest,cam_wrist", "--image-size", "120x160", "--chunk-size", "20",
                    "--steps", "20", "--batch-size", "4", "--out", ckpt], check=True, cwd=torch_dir,
                   stdout=subprocess.DEVNULL)
    subprocess.run([PYTHON, "-m", "omniadapt.export", ckpt, onnx, "--spatial-attention"], check=True, cwd=torch_dir,
                   stdout=subprocess.DEVNULL)
    subprocess.run([os.path.join(bin_dir, "omni-convert"), onnx, "-o", model], check=True, stdout=subprocess.DEVNULL)
    return model


def rss_kib(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        return None
    return None


def fault_rows(faults, progress, end):
    """Each fault's window [injected, next fault): did the loop hold, did it recover."""
    rows = []
    for i, (t, name) in enumerate(faults):
        t_next = faults[i + 1][0] if i + 1 < len(faults) else end
        window = [p for p in progress if t <= p["t"] < t_next]
        before = [p for p in progress if p["t"] < t]
        if not window or not before:
            rows.append({"fault": name, "t": round(t, 1), "verdict": "not observed (no progress lines)"})
            continue
        b, last = before[-1], window[-1]
        holds = last["holds"] - b["holds"]
        losses = last["link_losses"] - b["link_losses"]
        reconnects = last["reconnects"] - b["reconnects"]
        # Moving at the end of the window: commands went out over its last two progress lines.
        moving = len(window) >= 2 and window[-1]["commands"] > window[-2]["commands"] and \
            (losses == 0 or reconnects > 0)
        if not moving:
            verdict = "NOT RECOVERED"
        elif holds or losses:
            verdict = "held, recovered"
        else:
            verdict = "absorbed (no hold needed)"
        rows.append({"fault": name, "t": round(t, 1), "holds": holds, "link_losses": losses,
                     "reconnects": reconnects, "verdict": verdict})
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("minutes", nargs="?", type=float, default=30, help="length of the run (default 30)")
    ap.add_argument("--fault-every", type=float, default=8, help="seconds between faults (default 8; 0: none)")
    ap.add_argument("--cpu-hog", action="store_true", help="a busy process per CPU beside the app")
    ap.add_argument("--realtime-priority", type=int, default=0, help="loop.realtime_priority for the run (default 0)")
    ap.add_argument("--warm-up", type=float, default=None, help="seconds before RSS growth counts (default: "
                    "a tenth of the run, at most 60)")
    ap.add_argument("--model", help="the policy (.omni) for the sim cameras")
    ap.add_argument("--output-dir", default=os.path.join(ROOT, "build", "soak"))
    ap.add_argument("--bin", default=os.path.join(ROOT, os.environ.get("OMNI_BUILD_DIR", "build"), "bin"))
    args = ap.parse_args(argv)
    if args.minutes <= 0 or (args.fault_every != 0 and args.fault_every < 6):
        ap.error("MINUTES must be positive and --fault-every 0 or at least 6 s (the reconnect backoff reaches 2 s)")
    seconds = args.minutes * 60
    warm_up = args.warm_up if args.warm_up is not None else min(60.0, seconds / 10)
    out = os.path.abspath(args.output_dir)
    os.makedirs(out, exist_ok=True)

    with tempfile.TemporaryDirectory(prefix="omni-soak-") as work:
        model = os.path.abspath(args.model) if args.model else None
        demo = os.path.join(ROOT, "build", "demo", "omniadapt_demo.omni")
        if not model:
            model = demo if os.path.exists(demo) else throwaway_model(args.bin, work)
        link = os.path.join(work, "inspire")
        port = 20000 + 2 * (os.getpid() % 10000)
        camera_port = port + 1
        fakes = subprocess.Popen([os.path.join(args.bin, "omni-fake-devices"), "--realman-port", str(port),
                                  "--inspire-link", link, "--camera-port", str(camera_port)],
                                 stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
        wrist = (f"{{name: cam_wrist, source: stream, url: 'http://127.0.0.1:{camera_port}/stream.mjpg', "
                 "width: 160, height: 120}")
        hogs = []
        try:
            if args.cpu_hog:
                hogs = [subprocess.Popen([PYTHON, "-c", "while True: pass"]) for _ in range(os.cpu_count() or 1)]
            for _ in range(100):
                if os.path.exists(link):
                    break
                time.sleep(0.05)
            log(f"soak: {args.minutes:g} min, " + (f"a fault every {args.fault_every:g} s" if args.fault_every else "no faults")
                + (f", {len(hogs)} CPU hogs" if hogs else "") + f", realtime priority {args.realtime_priority}, policy {model}")
            app = subprocess.Popen([os.path.join(args.bin, "omni-robot"), "run", "--config", CONFIG,
                                    "--set", f"robot.limbs[0].port={port}", "--set", f"robot.limbs[1].device={link}",
                                    "--set", f"cameras[2]={wrist}",
                                    "--set", f"policy.model={model}", "--set", "outputs.video=false",
                                    "--set", "outputs.snapshot_every=0", "--set",
                                    f"loop.realtime_priority={args.realtime_priority}", "--duration", str(seconds),
                                    "--output-dir", os.path.join(out, "run")],
                                   stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            start = time.monotonic()
            progress, tail = [], []

            def read_output():
                for line in app.stdout:
                    m = PROGRESS.match(line)
                    if m:
                        progress.append({"t": time.monotonic() - start, "commands": int(m[2]), "holds": int(m[3]),
                                         "link_losses": int(m[4]), "reconnects": int(m[5])})
                    else:
                        tail.append(line.rstrip())
                        del tail[:-60]
            reader = threading.Thread(target=read_output, daemon=True)
            reader.start()

            rss, faults, pending_end = [], [], None
            next_fault, k, next_sample = (args.fault_every or float("inf")), 0, 0.0
            while app.poll() is None:
                now = time.monotonic() - start
                if now >= next_sample:
                    kib = rss_kib(app.pid)
                    if kib is not None:
                        rss.append((round(now, 1), kib))
                    next_sample += 2
                if pending_end and now >= pending_end[0]:
                    fakes.stdin.write(pending_end[1] + "\n")
                    fakes.stdin.flush()
                    pending_end = None
                if now >= next_fault and now < seconds - args.fault_every:
                    name, ender = FAULTS[k % len(FAULTS)]
                    fakes.stdin.write(name + "\n")
                    fakes.stdin.flush()
                    faults.append((now, name))
                    if ender:
                        pending_end = (now + args.fault_every / 3, ender)
                    k += 1
                    next_fault += args.fault_every
                time.sleep(0.05)
            reader.join(timeout=5)
            end = time.monotonic() - start
        finally:
            for p in [fakes, *hogs]:
                p.terminate()
                p.wait(timeout=10)
        if app.returncode != 0:
            print("\n".join(tail), file=sys.stderr)
            log(f"soak: omni-robot run failed (exit {app.returncode})")
            return 1

    with open(os.path.join(out, "run", "metrics.json")) as f:
        metrics = json.load(f)
    rows = fault_rows(faults, progress, end)
    warm = [kib for t, kib in rss if t >= warm_up]
    growth_kib = (warm[-1] - warm[0]) if len(warm) >= 2 else None
    misses = {name: t["deadline_misses"] for name, t in metrics["threads"].items()}
    counters = metrics["counters"]
    report = {"minutes": args.minutes, "fault_every_s": args.fault_every, "cpu_hogs": args.cpu_hog,
              "realtime_priority": args.realtime_priority, "warm_up_s": warm_up, "model": model,
              "rss_kib": rss, "rss_growth_after_warm_up_kib": growth_kib, "deadline_misses": misses,
              "faults": rows, "counters": counters}
    tmp = os.path.join(out, "soak.json.tmp")
    with open(tmp, "w") as f:
        json.dump(report, f, indent=2)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, os.path.join(out, "soak.json"))

    print(f"\nRSS (MiB) every {max(1, len(rss) // 12) * 2} s:",
          " ".join(f"{kib / 1024:.1f}" for _, kib in rss[::max(1, len(rss) // 12)]))
    print(f"RSS growth after the {warm_up:.0f} s warm-up: "
          + (f"{growth_kib / 1024:+.2f} MiB" if growth_kib is not None else "- (run too short)"))
    print("deadline misses: " + ", ".join(f"{n} {m}" for n, m in misses.items()))
    print(f"holds: link lost {counters['holds_robot_link_lost']:.0f}, no fresh action "
          f"{counters['holds_no_fresh_action']:.0f}; link losses {counters['link_losses']:.0f}, "
          f"reconnects {counters['reconnects']:.0f}; camera errors {counters['camera_errors']:.0f}")
    print(f"\n{'t s':>7}  {'fault':12} {'holds':>5} {'losses':>6} {'reconn':>6}  verdict")
    for r in rows:
        print(f"{r['t']:7.1f}  {r['fault']:12} {r.get('holds', '-'):>5} {r.get('link_losses', '-'):>6} "
              f"{r.get('reconnects', '-'):>6}  {r['verdict']}")
    bad = [r for r in rows if r["verdict"] == "NOT RECOVERED"]
    log(f"soak: {len(rows)} faults, {len(bad)} not recovered; {os.path.join(out, 'soak.json')}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
