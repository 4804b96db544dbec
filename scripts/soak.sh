#!/usr/bin/env bash
# Soak run of omni-robot against the fake devices with a fault every few seconds
# (scripts/soak.py says what it injects and reports). Builds first (setup.sh).
#   scripts/soak.sh              # 30 minutes
#   scripts/soak.sh 1            # one minute (what CI runs)
#   OMNI_SKIP_SETUP=1 scripts/soak.sh 5 --fault-every 6
set -euo pipefail
cd "$(dirname "$0")/.."
[ "${OMNI_SKIP_SETUP:-0}" = 1 ] || ./scripts/setup.sh
exec /usr/bin/python3 scripts/soak.py "$@"
