#!/usr/bin/env bash
# scripts/experiments.py end to end, as small as it goes: one row (2 demonstrations, 5
# training steps, 1 trial in one condition); checks the files and their keys, never a rate.
# usage: experiments_smoke_test.sh EXPERIMENTS_PY BIN_DIR
set -u
EXPERIMENTS=$1
BIN=$2
. "$(dirname "$0")/cli_expect.sh"

expect 0 "usage: experiments.py" -- /usr/bin/python3 "$EXPERIMENTS" --help
expect 2 "unknown condition" -- /usr/bin/python3 "$EXPERIMENTS" --conditions moon --bin "$BIN" --output-dir "$T/x"
expect 0 "done in" -- /usr/bin/python3 "$EXPERIMENTS" --row ominiadapt --episodes 2 --steps 5 --trials 1 \
  --conditions train --bin "$BIN" --output-dir "$T/run"
for f in results.json results.md success.png; do
  [ -s "$T/run/$f" ] || fail "no $f"
done
/usr/bin/python3 - "$T/run/results.json" <<'PY' || fail "results.json lacks keys"
import json, sys
r = json.load(open(sys.argv[1]))
cell = r["rows"]["ominiadapt"]["cells"]["train"]
for key in ("trials", "target", "pick", "success", "success_interval", "seeds", "eval_json"):
    assert key in cell, key
assert cell["trials"] == 1 and cell["seeds"] == [1000]
for key in ("model", "train_seconds", "steps", "tables"):
    assert key in r["rows"]["ominiadapt"], key
assert r["last_run"]["steps"] == 5
PY
grep -q "^## Methods" "$T/run/results.md" || fail "results.md has no methods table"
rm "$T/run/results.md"
expect 0 "done in" -- /usr/bin/python3 "$EXPERIMENTS" --report-only --output-dir "$T/run"
[ -s "$T/run/results.md" ] || fail "--report-only wrote no results.md"
expect 2 "holds no finished run" -- /usr/bin/python3 "$EXPERIMENTS" --report-only --output-dir "$T/empty"

if [ "$failures" -eq 0 ]; then echo "experiments smoke: all checks passed"; else echo "experiments smoke: $failures failed"; exit 1; fi
