# Shared helpers of the CLI test scripts (sourced: `. tests/cli/expect.sh`). The script sets
# OUT (its scratch folder) first; each check that fails prints why and counts in $failures.
#   expect CODE command...   runs the command, its output in $OUT/log; fails on another exit code
#   expect_log TEXT          fails when $OUT/log lacks TEXT (fixed string)
#   reject_log TEXT          fails when $OUT/log holds TEXT
#   fail MESSAGE             counts a failure
failures=0
fail() {
  echo "FAIL: $*"
  failures=$((failures + 1))
}
expect() {
  want=$1
  shift
  "$@" >"$OUT/log" 2>&1
  got=$?
  if [ "$got" -ne "$want" ]; then
    cat "$OUT/log"
    fail "expected exit $want, got $got: $*"
  fi
}
expect_log() {
  grep -qF -- "$1" "$OUT/log" || { cat "$OUT/log"; fail "output lacks: $1"; }
}
reject_log() {
  if grep -qF -- "$1" "$OUT/log"; then
    cat "$OUT/log"
    fail "output has: $1"
  fi
}
