#!/usr/bin/env bash
# A/B of two builds of libomni.so on one model: omni-run with the one library, then the other,
# alternating round by round (the host's load drifts from minute to minute), pinned to cores
# 0 ... threads - 1. Prints each side's median latencies and, per step, the smallest of its
# medians over the rounds: the steps that moved most, and the sum.
set -euo pipefail

usage() {
  cat <<'EOF'
usage: bench/ab_libs.sh [options] OLD_LIB_DIR NEW_LIB_DIR MODEL.omni [omni-run args...]

OLD_LIB_DIR and NEW_LIB_DIR each hold a libomni.so (copy build/lib/libomni.so there before
and after a change); omni-run finds it through LD_LIBRARY_PATH, which comes before its
RUNPATH. Extra arguments go to omni-run (default: --random-inputs).

options:
  --omni-run PATH   the omni-run binary (default build/bin/omni-run)
  --threads N       threads (default 1)
  --runs N          timed runs per round and side (default 20)
  --rounds K        alternating rounds (default 3)
  --top N           steps listed (default 8: the N/2 that gained most and lost most)
  -h, --help        this help

example:
  cp build/lib/libomni.so /tmp/a/ && (make the change, rebuild) && cp build/lib/libomni.so /tmp/b/
  bench/ab_libs.sh --threads 2 /tmp/a /tmp/b build/peers/models/resnet18.omni
EOF
}

omni_run=build/bin/omni-run threads=1 runs=20 rounds=3 top=8
while [[ $# -gt 0 ]]; do
  case "$1" in
    --omni-run) omni_run=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    --rounds) rounds=$2; shift 2 ;;
    --top) top=$2; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    --) shift; break ;;
    -*) echo "ab_libs.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) break ;;
  esac
done
[[ $# -ge 3 ]] || { usage >&2; exit 2; }
old=$1 new=$2 model=$3
shift 3
extra=("$@")
[[ ${#extra[@]} -gt 0 ]] || extra=(--random-inputs)
for dir in "$old" "$new"; do
  [[ -f $dir/libomni.so ]] || { echo "ab_libs.sh: no libomni.so in $dir" >&2; exit 2; }
done
[[ -x $omni_run ]] || { echo "ab_libs.sh: no omni-run at $omni_run (build first, or --omni-run)" >&2; exit 2; }

out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for round in $(seq "$rounds"); do
  for side in old new; do
    dir=$old
    [[ $side == new ]] && dir=$new
    echo "round $round/$rounds: $side ($dir)" >&2
    LD_LIBRARY_PATH=$dir taskset -c "0-$((threads - 1))" "$omni_run" "$model" --runs "$runs" --threads "$threads" \
      --profile "${extra[@]}" > "$out/$side.$round.txt"
  done
done

/usr/bin/python3 - "$out" "$rounds" "$top" <<'PY'
import re, sys
out, rounds, top = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
def side(name):
    latencies, steps = [], {}
    for r in range(1, rounds + 1):
        for line in open(f"{out}/{name}.{r}.txt"):
            m = re.search(r"latency over \d+ runs: median ([\d.]+)", line)
            if m:
                latencies.append(float(m.group(1)))
            m = re.match(r"\s*([\d.]+)\s+[\d.]+%\s+(\S+ '[^']*')", line)
            if m:
                steps[m.group(2)] = min(steps.get(m.group(2), float("inf")), float(m.group(1)))
    return sorted(latencies), steps
(old_lat, old), (new_lat, new) = side("old"), side("new")
print("median latency per round, ms: old", old_lat, " new", new_lat)
print("sum over steps of each step's smallest median: old %.3f ms, new %.3f ms" % (sum(old.values()), sum(new.values())))
diffs = sorted((new[k] - old[k], k) for k in old if k in new)
if len(diffs) > top:
    diffs = diffs[: top // 2] + diffs[len(diffs) - top // 2 :]
for d, k in diffs:
    print("%+8.3f ms  old %8.3f  new %8.3f  %s" % (d, old[k], new[k], k))
PY
