#!/usr/bin/env bash
# The paper's experiments in simulation: OminiAdapt against ACT and HIT, the mask, attention,
# DABN and training-scene ablations (scripts/experiments.py says what and how). Builds first
# (setup.sh).
#   scripts/experiments.sh --quick                 # the whole pipeline, small (under 15 min)
#   scripts/experiments.sh --table attention       # one table; results.json merges across runs
#   OMNI_SKIP_SETUP=1 scripts/experiments.sh ...   # use the existing build
set -euo pipefail
cd "$(dirname "$0")/.."
[ "${OMNI_SKIP_SETUP:-0}" = 1 ] || ./scripts/setup.sh
exec /usr/bin/python3 scripts/experiments.py "$@"
