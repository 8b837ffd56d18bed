#!/bin/sh
# One set of default eval speeds: what `kestrel eval --help` prints (from
# EvalOptions::speeds_mps) is what README.md and docs/flight.md quote.
set -u
KESTREL=$1
ROOT=$2
speeds=$("$KESTREL" eval --help | sed -n 's/.*--speeds TEXT=\([0-9.,]*\) .*/\1/p')
[ -n "$speeds" ] || { "$KESTREL" eval --help; echo "FAIL: no default in --help"; exit 1; }
for doc in README.md docs/flight.md; do
  grep -q "speeds $speeds m/s (the default)\|flies $speeds m/s" "$ROOT/$doc" ||
    { echo "FAIL: $doc does not quote the default speeds $speeds"; exit 1; }
done
echo "eval default speeds test: OK ($speeds)"
