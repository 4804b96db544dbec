# Sourced by the CLI tests: a scratch folder $T, fail(), expect(), and finish NAME.
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

# expect CODE PATTERN -- command...: the exit code is CODE and the output matches PATTERN.
expect() {
  local code=$1 pattern=$2
  shift 3
  local out rc
  out=$("$@" 2>&1)
  rc=$?
  [ "$rc" -eq "$code" ] || fail "'$*' exited $rc, expected $code; output: $out"
  echo "$out" | grep -qE -- "$pattern" || fail "'$*' output lacks /$pattern/: $out"
}
