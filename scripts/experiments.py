#!/usr/bin/python3
"""The paper's experiments in simulation: OminiAdapt against ACT and HIT, the mask,
attention and DABN ablations, and training on two scenes (testing in a third), every row trained on the same demonstrations with the same
steps and seed, and evaluated with `omni-robot eval` on the same held-out seeds in the four
scene variants. Run through scripts/experiments.sh (which builds first).

  scripts/experiments.sh [--quick] [--table methods|masks|attention|dabn|scenes|all] [--row NAME]...
                         [--conditions train,new_scene,...] [--output-dir DIR]
  scripts/experiments.sh --report-only [--output-dir DIR]   # the tables again, from results.json
  scripts/experiments.sh --jobs 1      # rows trained one after another (2 torch threads each)

Writes OUT/results.json (every cell: trials, target, pick, success with 95% Wilson
intervals, the eval.json it came from, the model and its training time; merged across runs,
so tables can run one at a time), OUT/results.md (the paper's tables with its numbers
beside ours) and OUT/success.png (success per row and condition).
"""

import argparse
import concurrent.futures
import json
import os
import subprocess
import sys
import threading
import time

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
PYTHON = "/usr/bin/python3"
CONFIGS = os.path.join(ROOT, "apps", "robot", "configs")
CONDITIONS = {"train": "sim.yaml", "new_scene": "sim_new_scene.yaml",
              "obstruction": "sim_obstruction.yaml", "dynamic": "sim_dynamic.yaml"}

# A row: what it trains (omniadapt.train flags), the masking its demonstrations and eval use,
# extra eval settings, and the tables it belongs to. Its demonstrations: one task "pick" from
# sim.yaml unless "tasks" lists (task name, scene config) pairs, the demonstrations split
# evenly between them, each trained as its own DABN task.
OMNIADAPT = {"mask": "background", "train": [], "tables": ["methods", "masks", "attention", "dabn", "scenes"]}
ROWS = {
    "ominiadapt": OMNIADAPT,
    "act": {"mask": "none", "train": ["--attention", "none", "--norm", "frozen", "--cvae", "--loss", "l1"],
            "tables": ["methods"]},
    "hit": {"mask": "none", "train": ["--variant", "hit", "--attention", "none", "--norm", "frozen"],
            "tables": ["methods"]},
    "mask_apple": {"mask": "object", "train": [], "tables": ["masks"]},
    "mask_hand": {"mask": "hand", "train": [], "tables": ["masks"]},
    "mask_none": {"mask": "none", "train": [], "tables": ["masks"]},
    "no_cam": {"mask": "background", "train": ["--attention", "spatial"], "tables": ["attention"]},
    "no_sam": {"mask": "background", "train": ["--attention", "channel"], "tables": ["attention"]},
    "no_cbam": {"mask": "background", "train": ["--attention", "none"], "tables": ["attention"]},
    "no_dabn": {"mask": "background", "train": ["--norm", "frozen"], "tables": ["dabn"]},
    # The OminiAdapt model itself, its DABN statistics updated online during each trial.
    "dabn_adapt": {"same_model_as": "ominiadapt", "mask": "background", "train": [], "eval": ["--dabn", "adapt"],
                   "tables": ["dabn"]},
    # The paper's "25 samples each in Scene 1 and Scene 2, test in Scene 3": the same number of
    # demonstrations, half from each training scene, as two DABN tasks; evaluated with scene 1's
    # statistics (new_scene is the third scene).
    "two_scenes": {"mask": "background", "train": [], "tasks": [("scene1", "sim.yaml"), ("scene2", "sim_scene2.yaml")],
                   "eval": ["--task", "scene1"], "tables": ["scenes"]},
}

# The paper's numbers (percent; ../shared/seed/ominiadapt-paper.tex), for the comparison.
PAPER = {
    "methods": {"ominiadapt": {"train": 90}, "act": {"train": 35}, "hit": {"train": 35}},
    "masks": {"mask_apple": {"target": 70, "pick": 70, "train": 60}, "mask_hand": {"target": 90, "pick": 70, "train": 70},
              "ominiadapt": {"target": 90, "pick": 80, "train": 80}},
    "attention": {"no_cam": {"train": 60, "obstruction": 40, "new_scene": 40, "dynamic": 30},
                  "no_sam": {"train": 40, "obstruction": 40, "new_scene": 30, "dynamic": 40},
                  "no_cbam": {"train": 40, "obstruction": 10, "new_scene": 10, "dynamic": 20},
                  "ominiadapt": {"train": 90, "obstruction": 70, "new_scene": 70, "dynamic": 90}},
    "dabn": {"no_dabn": {"train": 90, "obstruction": 70, "new_scene": 70, "dynamic": 70},
             "ominiadapt": {"train": 90, "obstruction": 70, "new_scene": 70, "dynamic": 90}},
}
TABLE_TITLES = {"methods": "Methods (the paper's Table: picking apples)",
                "masks": "Mask ablation", "attention": "Attention ablation", "dabn": "DABN ablation",
                "scenes": "Training scenes (one scene, or half the demonstrations in each of two)"}


_LOG_LOCK = threading.Lock()  # trainings side by side log from two threads


def log(msg):
    with _LOG_LOCK:
        print(f"[{time.strftime('%H:%M:%S')}] {msg}", flush=True)


def run(cmd, **kw):
    subprocess.run(cmd, check=True, **kw)


class Experiments:
    def __init__(self, args):
        self.args = args
        self.out = os.path.abspath(args.output_dir)
        self.bin = os.path.abspath(args.bin)
        os.makedirs(self.out, exist_ok=True)
        self.results_path = os.path.join(self.out, "results.json")
        self.results = {"rows": {}}
        if os.path.exists(self.results_path):
            with open(self.results_path) as f:
                self.results = json.load(f)

    def save(self):
        tmp = self.results_path + ".tmp"
        with open(tmp, "w") as f:
            json.dump(self.results, f, indent=2, sort_keys=True)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, self.results_path)

    def demos(self, mask, config="sim.yaml", episodes=None):
        """`episodes` demonstrations (default --episodes) in the scene of `config`, with `mask`
        applied to the stored frames: the same episodes (worlds and expert trajectories) for
        every masking mode."""
        episodes = episodes or self.args.episodes
        scene = os.path.splitext(config)[0]
        d = os.path.join(self.out, "demos", f"{episodes}_{mask}" + ("" if scene == "sim" else f"_{scene}"))
        if len([f for f in os.listdir(d) if f.endswith(".hdf5")] if os.path.isdir(d) else []) != episodes:
            log(f"recording {episodes} demonstrations in {config}, masking {mask}")
            run([os.path.join(self.bin, "omni-robot"), "record", "--config", os.path.join(CONFIGS, config),
                 "--set", "loop.clock=simulated", "--set", f"record.episodes={episodes}",
                 "--set", f"masking.mode={mask}", "--output-dir", d, "--quiet"])
        return d

    def task_args(self, spec):
        """omniadapt.train's --task flags for a row: its scenes share the demonstrations."""
        tasks = spec.get("tasks", [("pick", "sim.yaml")])
        share = self.args.episodes // len(tasks)
        return [a for name, config in tasks
                for a in ("--task", f"{name}={self.demos(spec['mask'], config, share if len(tasks) > 1 else None)}")]

    def model(self, name, row):
        """Trains, exports and converts a row's policy (once; kept in OUT/models)."""
        source = row.get("same_model_as", name)
        spec = ROWS[source]
        threads = 2 if self.args.jobs == 1 else 1  # torch threads per training: the 2 cores shared
        # (Torch's float reductions differ with the thread count: so do the models.)
        path = os.path.join(self.out, "models", f"{source}_{self.args.episodes}demos_{self.args.steps}steps"
                            + ("" if threads == 2 else f"_{threads}thread") + ".omni")
        meta = path + ".json"
        if not os.path.exists(path):
            os.makedirs(os.path.dirname(path), exist_ok=True)
            tasks = self.task_args(spec)
            log(f"training {source} ({' '.join(spec['train']) or 'the defaults'}), {self.args.steps} steps")
            ckpt, onnx = path[:-5] + ".pt", path[:-5] + ".onnx"
            start = time.monotonic()
            # Side by side, each trainer's progress goes to its own log (interleaved it is unreadable).
            with open(path[:-5] + ".train.log", "w") if self.args.jobs > 1 else open(os.devnull) as train_log:
                run([PYTHON, "-m", "omniadapt.train", *tasks, "--config", "tiny",
                     "--cameras", "cam_high,cam_chest,cam_wrist", "--image-size", "120x160", "--chunk-size", "20",
                     "--steps", str(self.args.steps), "--batch-size", "16", "--lr", "1e-3", "--seed", "0",
                     "--threads", str(threads), "--out", ckpt, *spec["train"]], cwd=os.path.join(ROOT, "converters", "torch"),
                    **({"stdout": train_log, "stderr": subprocess.STDOUT} if self.args.jobs > 1 else {}))
            seconds = time.monotonic() - start
            log(f"trained {source} in {seconds:.0f} s")
            sam = "--attention" not in spec["train"] or spec["train"][spec["train"].index("--attention") + 1] in ("cbam", "spatial")
            run([PYTHON, "-m", "omniadapt.export", ckpt, onnx] + (["--spatial-attention"] if sam else []),
                cwd=os.path.join(ROOT, "converters", "torch"), stdout=subprocess.DEVNULL)
            run([os.path.join(self.bin, "omni-convert"), onnx, "-o", path + ".tmp"], stdout=subprocess.DEVNULL)
            os.replace(path + ".tmp", path)
            with open(meta, "w") as f:
                json.dump({"train_seconds": seconds, "steps": self.args.steps, "flags": spec["train"]}, f)
        with open(meta) as f:
            return path, json.load(f)

    def train_all(self, names):
        """Every model the rows need, --jobs at a time; their demonstrations recorded first."""
        sources = list(dict.fromkeys(ROWS[n].get("same_model_as", n) for n in names))
        for source in sources:
            self.task_args(ROWS[source])  # records what is missing, one recording at a time
        with concurrent.futures.ThreadPoolExecutor(self.args.jobs) as pool:
            for _ in pool.map(lambda source: self.model(source, ROWS[source]), sources):
                pass

    def evaluate(self, name, row, condition, trials):
        model, meta = self.model(name, row)
        out = os.path.join(self.out, "eval", name, condition)
        run([os.path.join(self.bin, "omni-robot"), "eval", "--config", os.path.join(CONFIGS, CONDITIONS[condition]),
             "--set", f"policy.model={model}", "--set", f"masking.mode={row['mask']}", "--trials", str(trials),
             "--seed", "1000", "--set", "eval.video_trials=1", "--output-dir", out, "--quiet", *row.get("eval", [])])
        with open(os.path.join(out, "eval.json")) as f:
            e = json.load(f)
        keys = ("trials", "seeds") + tuple(f"{k}{s}" for k in ("target", "pick", "success") for s in ("", "_interval"))
        cell = {k: e[k] for k in keys}
        cell["eval_json"] = os.path.join(out, "eval.json")
        entry = self.results["rows"].setdefault(name, {"cells": {}})
        entry.update({"model": model, "train_seconds": meta["train_seconds"], "steps": meta["steps"],
                      "train_flags": meta["flags"], "mask": row["mask"], "eval_flags": row.get("eval", []),
                      "tables": row["tables"]})
        entry["cells"][condition] = cell
        self.save()
        log(f"{name} in {condition}: success {e['success']}/{e['trials']}")

    def rows_to_run(self):
        if self.args.row:
            return self.args.row
        tables = set(TABLE_TITLES) if self.args.table == "all" else {self.args.table}
        return [n for n, r in ROWS.items() if tables & set(r["tables"])]

    def trials_for(self, row):
        if self.args.trials:
            return self.args.trials
        return 20 if "methods" in row["tables"] else 10


def percent(cell, key):
    if not cell:
        return "-"
    lo, hi = cell[f"{key}_interval"]
    return f"{cell[key]}/{cell['trials']} ({100 * cell[key] / cell['trials']:.0f}% [{100 * lo:.0f}, {100 * hi:.0f}])"


def first_trials(cell, key, n):
    """`key` successes over the cell's first n trials (its eval.json keeps every trial)."""
    with open(cell["eval_json"]) as f:
        per_trial = json.load(f)["per_trial"][:n]
    return f"{sum(bool(t[key]) for t in per_trial)}/{n}"


def markdown(results, meta):
    rows = results["rows"]
    lines = [f"# OminiAdapt experiments in simulation", "", meta, "",
             "Each cell: successes/trials (percent, 95% Wilson interval); the paper's number beside it. "
             "Every row trained on the same demonstrations with the same steps and seed; every cell on "
             "the same held-out seeds (1000 ...).", ""]
    for table, title in TABLE_TITLES.items():
        names = [n for n, r in rows.items() if table in r.get("tables", [])]
        if not names:
            continue
        lines += [f"## {title}", "", "| row | " + " | ".join(f"{c} success | paper" for c in CONDITIONS)
                  + " | train target | paper | train pick | paper | training s |",
                  "|---" * (2 + 2 * len(CONDITIONS) + 4) + "|"]
        # A row with more trials than the table's others (OminiAdapt's 20 beside ablations' 10)
        # also shows its count over their seeds, the first ones: like for like.
        fewest = min(c["trials"] for n in names for c in rows[n]["cells"].values())

        def cell_text(cell, key):
            text = percent(cell, key)
            if cell and cell["trials"] > fewest:
                text += f"; first {fewest}: {first_trials(cell, key, fewest)}"
            return text

        for n in names:
            r, paper = rows[n], PAPER.get(table, {}).get(n, {})
            cells = [f"{cell_text(r['cells'].get(c), 'success')} | {paper.get(c, '-')}" for c in CONDITIONS]
            train = r["cells"].get("train")
            lines.append(f"| {n} | " + " | ".join(cells) + f" | {cell_text(train, 'target')} | {paper.get('target', '-')}"
                         f" | {cell_text(train, 'pick')} | {paper.get('pick', '-')} | {r['train_seconds']:.0f} |")
        lines.append("")
    return "\n".join(lines) + "\n"


def chart(results, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = list(results["rows"])
    fig, ax = plt.subplots(figsize=(max(6, 1.2 * len(names)), 4))
    width = 0.8 / len(CONDITIONS)
    for i, c in enumerate(CONDITIONS):
        vals = []
        for n in names:
            cell = results["rows"][n]["cells"].get(c)
            vals.append(100 * cell["success"] / cell["trials"] if cell else 0)
        ax.bar([x + i * width for x in range(len(names))], vals, width, label=c)
    ax.set_xticks([x + 0.4 - width / 2 for x in range(len(names))])
    ax.set_xticklabels(names, rotation=30, ha="right")
    ax.set_ylabel("success %")
    ax.set_ylim(0, 100)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path + ".tmp.png", dpi=100)
    os.replace(path + ".tmp.png", path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="10 demos, 300 steps, 2 trials per cell (the whole pipeline, fast)")
    ap.add_argument("--table", choices=list(TABLE_TITLES) + ["all"], default="all", help="run one table's rows")
    ap.add_argument("--row", action="append", choices=list(ROWS), help="run these rows only (repeatable)")
    ap.add_argument("--conditions", default=",".join(CONDITIONS), help="comma-separated scene conditions")
    ap.add_argument("--episodes", type=int, default=None, help="demonstrations (default 50, quick 10)")
    ap.add_argument("--steps", type=int, default=None, help="training steps per row (default 3000, quick 300)")
    ap.add_argument("--trials", type=int, default=None, help="trials per cell (default 20 methods / 10 ablations, quick 2)")
    ap.add_argument("--jobs", type=int, choices=(1, 2), default=2,
                    help="rows trained side by side, each with 2/JOBS torch threads (default 2: 1.6x the "
                         "training throughput of 1 on 2 cores)")
    ap.add_argument("--output-dir", default=os.path.join(ROOT, "build", "experiments"))
    ap.add_argument("--bin", default=os.path.join(ROOT, os.environ.get("OMNI_BUILD_DIR", "build"), "bin"),
                    help="where omni-robot and omni-convert are (default build/bin)")
    ap.add_argument("--report-only", action="store_true",
                    help="run nothing: write results.md and success.png again from results.json")
    args = ap.parse_args(argv)
    args.episodes = args.episodes or (10 if args.quick else 50)
    args.steps = args.steps or (300 if args.quick else 3000)
    args.trials = args.trials or (2 if args.quick else None)
    conditions = args.conditions.split(",")
    bad = [c for c in conditions if c not in CONDITIONS]
    if bad:
        ap.error(f"unknown condition(s) {bad}; known: {list(CONDITIONS)}")

    ex = Experiments(args)
    if args.report_only:
        if "last_run" not in ex.results:
            ap.error(f"{ex.results_path} holds no finished run to report")
    else:
        commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True).stdout.strip()
        start = time.monotonic()
        ex.train_all(ex.rows_to_run())
        for name in ex.rows_to_run():
            for c in conditions:
                ex.evaluate(name, ROWS[name], c, ex.trials_for(ROWS[name]))
        ex.results["last_run"] = {"date": time.strftime("%Y-%m-%d %H:%M"), "commit": commit,
                                  "seconds": time.monotonic() - start, "episodes": args.episodes, "steps": args.steps,
                                  "argv": argv or sys.argv[1:]}
        ex.save()
    run_ = ex.results["last_run"]
    meta = (f"{run_['date']}, commit {run_['commit']}, `scripts/experiments.sh {' '.join(run_['argv'])}`: "
            f"{run_['episodes']} demonstrations, {run_['steps']} training steps per row; that run took "
            f"{run_['seconds'] / 60:.1f} min.")
    md = os.path.join(ex.out, "results.md")
    with open(md + ".tmp", "w") as f:
        f.write(markdown(ex.results, meta))
    os.replace(md + ".tmp", md)
    chart(ex.results, os.path.join(ex.out, "success.png"))
    log(f"done in {run_['seconds'] / 60:.1f} min: {ex.results_path}, {md}, {os.path.join(ex.out, 'success.png')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
