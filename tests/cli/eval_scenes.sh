#!/bin/sh
# `kestrel eval` on the user's worlds: --scenes DIR flies every scene of the folder, sorted by
# name, each in its own row block; on a fixed scene the trials differ only by what is random
# in the flight: gt (nothing random) flies one trial per speed, noisy its --trials, and its
# two trials are different flights. A file that is not a scene, a procedural option beside
# --scene, or two scenes of one name are exit-2 errors naming them.
# Usage: eval_scenes.sh KESTREL ROOT WORKDIR
set -u
KESTREL=$1
ROOT=$2
OUT=$3
rm -rf "$OUT"
mkdir -p "$OUT/worlds" "$OUT/mixed"
. "$ROOT/tests/cli/expect.sh"
SCHEDULE=$ROOT/executive/examples/forest.yaml

expect 0 "$KESTREL" scene forest --seed 5 --length 10 -o "$OUT/worlds/b_forest.yaml"
expect 0 "$KESTREL" scene blocks --seed 3 --length 10 -o "$OUT/worlds/a_blocks.yaml"
expect 0 "$KESTREL" eval --schedule "$SCHEDULE" --scenes "$OUT/worlds" --speeds 6 --trials 2 \
  --ablations gt,noisy --jobs 2 --summaries-only --out "$OUT/sweep"
R=$OUT/sweep/results.md
cat "$R"
# One row block per scene, in name order; gt 1 trial, noisy 2.
[ "$(grep -n '^| a_blocks | 6 |' "$R" | head -n 1 | cut -d: -f1)" -lt \
  "$(grep -n '^| b_forest | 6 |' "$R" | head -n 1 | cut -d: -f1)" ] || fail "rows not in scene name order"
for s in a_blocks b_forest; do
  grep -q "^| $s | 6 | [0-9]* ([01]/1) | [0-9]* ([0-2]/2) |$" "$R" || fail "$s: not 1 gt trial and 2 noisy trials"
done
grep -qF "2 trials per cell for noisy (position noise, stereo depth noise); 1 trial per speed for gt (nothing random)" "$R" ||
  fail "results.md does not say what differs between trials"
[ "$(grep -c '"ablation": ' "$OUT/sweep/results.json")" -eq 6 ] || fail "results.json: not 6 flights"
# The two noisy trials on one scene are two flights (noise seeds 1000 and 1001), not one.
t0=$OUT/sweep/runs/a_blocks/noisy/v6/trial_0/summary.json
t1=$OUT/sweep/runs/a_blocks/noisy/v6/trial_1/summary.json
grep -q '"seed": 1000' "$t0" && grep -q '"seed": 1001' "$t1" || fail "noisy trials do not get seeds 1000, 1001"
a=$(sed -n 's/.*"min_clearance_m": \([-0-9.e]*\).*/\1/p' "$t0" | head -n 1)
b=$(sed -n 's/.*"min_clearance_m": \([-0-9.e]*\).*/\1/p' "$t1" | head -n 1)
[ -n "$a" ] && [ "$a" != "$b" ] || fail "noisy trials 0 and 1 flew the same flight (min clearance $a / $b)"
[ ! -e "$OUT/sweep/runs/a_blocks/gt/v6/trial_1" ] || fail "gt flew a second, identical trial"

# Errors: exit 2, naming the file or the options.
cp "$SCHEDULE" "$OUT/mixed/not_a_scene.yaml"
cp "$OUT/worlds/a_blocks.yaml" "$OUT/mixed/"
expect 2 "$KESTREL" eval --schedule "$SCHEDULE" --scenes "$OUT/mixed" --out "$OUT/bad"
expect_log "--scenes $OUT/mixed: not a scene: $OUT/mixed/not_a_scene.yaml:"
expect 2 "$KESTREL" eval --schedule "$SCHEDULE" --scene "$OUT/worlds/a_blocks.yaml" --scene-kind wall --out "$OUT/bad"
expect_log "--scene / --scenes fly the given worlds: --scene-kind, --density and --length do not apply"
rm "$OUT/mixed/not_a_scene.yaml"
expect 2 "$KESTREL" eval --schedule "$SCHEDULE" --scenes "$OUT/worlds" --scenes "$OUT/mixed" --out "$OUT/bad"
expect_log "a second scene named 'a_blocks'"
[ ! -e "$OUT/bad" ] || fail "a refused sweep wrote its folder"

[ "$failures" -eq 0 ] || { echo "$failures check(s) failed"; exit 1; }
echo "eval scenes test: OK"
