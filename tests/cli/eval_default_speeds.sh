#!/bin/sh
# One set of eval defaults: what `kestrel eval --help` prints (from EvalOptions,
# executive/flight/eval_sweep.hpp) is what README.md, docs/flight.md and docs/results.md
# quote, each as the one sentence "defaults: speeds S m/s, T trials, ablations A, seed N".
set -u
KESTREL=$1
ROOT=$2
help=$("$KESTREL" eval --help)
default_of() { printf '%s\n' "$help" | sed -n "s/.*--$1 [A-Z]*=\([^ ]*\).*/\1/p" | head -n 1; }
speeds=$(default_of speeds)
trials=$(default_of trials)
ablations=$(default_of ablations)
seed=$(default_of seed)
for v in "$speeds" "$trials" "$ablations" "$seed"; do
  [ -n "$v" ] || { printf '%s\n' "$help"; echo "FAIL: a default missing in --help"; exit 1; }
done
sentence="defaults: speeds $speeds m/s, $trials trials, ablations $ablations, seed $seed"
for doc in README.md docs/flight.md docs/results.md; do
  grep -qF "$sentence" "$ROOT/$doc" ||
    { echo "FAIL: $doc does not quote the eval $sentence"; exit 1; }
done
echo "eval default speeds test: OK ($sentence)"
