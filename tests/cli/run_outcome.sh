#!/bin/sh
# One outcome per run: a flight whose duration runs out is a "timeout" on the console, in
# the exit code and in summary.json (outcome and flight.outcome). A reused --out folder
# loses the files of the earlier run; one holding other files is refused without --force.
set -u
KESTREL=$1
SCHEDULE=$2
OUT=$3
rm -rf "$OUT"
mkdir -p "$OUT"
failures=0
fail() {
  echo "FAIL: $*"
  failures=$((failures + 1))
}

"$KESTREL" run "$SCHEDULE" --forest-seed 1 --duration 0.3 --no-pictures --out "$OUT/run" \
  >"$OUT/log" 2>&1
code=$?
[ "$code" -eq 1 ] || { cat "$OUT/log"; fail "a run out of time: exit $code, want 1"; }
grep -q "^kestrel: forest: timeout (exit 1)" "$OUT/log" || { cat "$OUT/log"; fail "console outcome"; }
grep -q "completed" "$OUT/log" && { cat "$OUT/log"; fail "console still says completed"; }
grep -q "^kestrel: flight forest seed 1: timeout" "$OUT/log" || fail "flight line"
node -e '
const s = JSON.parse(require("fs").readFileSync(process.argv[1], "utf8"));
const o = s.outcome, f = s.flight;
if (o.name !== "timeout" || o.exit_code !== 1 || f.outcome !== o.name || f.exit_code !== o.exit_code) {
  console.log("summary.json outcome " + JSON.stringify(o) + " flight " + f.outcome + " " + f.exit_code);
  process.exit(1);
}' "$OUT/run/summary.json" || fail "summary.json outcomes disagree"

# A reused folder: the earlier run's pictures (here a stand-in) do not survive.
printf 'old' >"$OUT/run/topdown.png"
"$KESTREL" run "$SCHEDULE" --forest-seed 2 --duration 0.2 --no-pictures -q --out "$OUT/run" \
  >"$OUT/log" 2>&1
[ -e "$OUT/run/topdown.png" ] && fail "a reused --out kept the earlier topdown.png"
[ -s "$OUT/run/trajectory.csv" ] || fail "the new run wrote no trajectory"

# A folder with a file that is not ours: refused (exit 2, naming it), then --force keeps it.
printf 'mine' >"$OUT/run/notes.txt"
"$KESTREL" run "$SCHEDULE" --forest-seed 2 --duration 0.2 --no-pictures -q --out "$OUT/run" \
  >"$OUT/log" 2>&1
code=$?
[ "$code" -eq 2 ] || fail "a folder with foreign files: exit $code, want 2"
grep -q "holds 1 file(s) a run does not write (notes.txt); choose another --out or add --force" \
  "$OUT/log" || { cat "$OUT/log"; fail "refusal message"; }
"$KESTREL" run "$SCHEDULE" --forest-seed 2 --duration 0.2 --no-pictures -q --force \
  --out "$OUT/run" >"$OUT/log" 2>&1
[ "$?" -eq 1 ] || { cat "$OUT/log"; fail "--force run"; }
[ "$(cat "$OUT/run/notes.txt")" = "mine" ] || fail "--force removed a file that is not ours"

# --scene given as the folder's own scene.yaml is flown, not removed.
"$KESTREL" run "$SCHEDULE" --scene "$OUT/run/scene.yaml" --duration 0.2 --no-pictures -q --force \
  --out "$OUT/run" >"$OUT/log" 2>&1
[ "$?" -eq 1 ] || { cat "$OUT/log"; fail "re-flying the folder's scene.yaml"; }
[ -s "$OUT/run/scene.yaml" ] || fail "the folder's scene.yaml was removed"

if [ "$failures" -ne 0 ]; then
  echo "$failures check(s) failed"
  exit 1
fi
echo "run outcome test: OK"
