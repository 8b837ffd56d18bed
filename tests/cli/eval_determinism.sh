#!/bin/sh
# `kestrel eval` twice with the same seed: identical result files (results.md/.csv/.json
# and both plots; timing.csv holds wall-clock times and is left out). Then the same sweep
# in two shards joined by `kestrel eval merge` gives the same results as the whole.
# Usage: eval_determinism.sh KESTREL SCHEDULE WORKDIR
set -eu
KESTREL=$1
SCHEDULE=$2
WORK=$3
rm -rf "$WORK"
mkdir -p "$WORK"
SWEEP="--schedule $SCHEDULE --speeds 3 --trials 2 --ablations gt --length 12 --seed 7 --summaries-only"
"$KESTREL" eval $SWEEP --jobs 2 --out "$WORK/a" > "$WORK/a.log" 2>&1 || { cat "$WORK/a.log"; exit 1; }
"$KESTREL" eval $SWEEP --jobs 1 --out "$WORK/b" > "$WORK/b.log" 2>&1 || { cat "$WORK/b.log"; exit 1; }
for f in results.md results.csv results.json success.png speed.png; do
  cmp "$WORK/a/$f" "$WORK/b/$f" || { echo "eval: $f differs between two runs of the same sweep"; exit 1; }
done
"$KESTREL" eval $SWEEP --shard 1/2 --out "$WORK/s1" > "$WORK/s1.log" 2>&1 || { cat "$WORK/s1.log"; exit 1; }
"$KESTREL" eval $SWEEP --shard 2/2 --out "$WORK/s2" > "$WORK/s2.log" 2>&1 || { cat "$WORK/s2.log"; exit 1; }
"$KESTREL" eval merge "$WORK/s1" "$WORK/s2" --out "$WORK/merged" > /dev/null
# The merged run_dir paths point into the shard folders; compare everything else.
for f in results.md results.csv; do
  sed 's#[^,( ]*runs/#runs/#' "$WORK/a/$f" > "$WORK/a.$f"
  sed 's#[^,( ]*runs/#runs/#' "$WORK/merged/$f" > "$WORK/m.$f"
  cmp "$WORK/a.$f" "$WORK/m.$f" || { echo "eval merge: $f differs from the unsharded sweep"; diff "$WORK/a.$f" "$WORK/m.$f"; exit 1; }
done
grep -q '"trials": 2' "$WORK/merged/results.json"
# --summaries-only keeps only summary.json in each run folder.
[ "$(ls "$WORK/a/runs/gt/v3/trial_0")" = "summary.json" ] || { echo "eval: --summaries-only kept more"; exit 1; }
echo "eval determinism: OK"
