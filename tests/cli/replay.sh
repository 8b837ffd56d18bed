#!/bin/bash
# `kestrel replay` as a user runs it (docs/replay.md): the TUM RGB-D sequence plays to its end
# (exit 0) and prints the timing table, the budget verdict and the summary line; bad input
# is exit 2 with the cause named.
#   replay.sh KESTREL DATA_DIR
# Exit 77 (ctest SKIP) without the data.
set -uo pipefail
kestrel=$1
seq=$2/tum_fr1_rpy_48
[ -d "$seq" ] || { echo "replay: SKIP: no data at $seq"; exit 77; }
tmp=$(mktemp -d /tmp/kestrel-replay-XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "replay: FAIL: $*"; exit 1; }

"$kestrel" replay "$seq" --out "$tmp/run" --set logger.depth_every_n=5 >"$tmp/out.txt" 2>"$tmp/err.txt"
code=$?
cat "$tmp/out.txt" "$tmp/err.txt"
[ $code = 0 ] || fail "exit $code (want 0)"
# The run's report line: outcome and the budget verdict (every task within budget, or
# OVER BUDGET: the tasks), as `kestrel run` prints it.
grep -qE "^kestrel: replay: sequence_end \(exit 0\).* jobs over budget \((every task within budget|OVER BUDGET: .*)\)" \
  "$tmp/out.txt" || fail "no outcome line with the budget verdict"
grep -qE "^task +rate_hz +wkr +jobs +exec_med" "$tmp/out.txt" && grep -qE "^mpc +30" "$tmp/out.txt" ||
  fail "no timing table"
grep -q "^kestrel replay: tum sequence: [0-9]* frames played" "$tmp/out.txt" || fail "no summary line"
for f in commands.csv horizons.csv trajectory.csv timing.csv summary.json; do
  [ -s "$tmp/run/$f" ] || fail "no $f in the run folder"
done
# One command per MPC job: the 1.57 s sequence + 0.1 s at 30 Hz.
rows=$(($(wc -l <"$tmp/run/commands.csv") - 1))
[ $rows -ge 45 ] && [ $rows -le 52 ] || fail "$rows commands (want 45..52)"

# The replay's folder exports to MCAP with the real frames' points and depth images
# (recorded by logger.depth_every_n=5), read back with @mcap/core when it is installed: its
# pose before the first depth frame (t < 0) is left out with a note, and there is no /scene.
for f in points.bin depth.bin; do [ -s "$tmp/run/$f" ] || fail "no $f in the replay's folder"; done
"$kestrel" export "$tmp/run" --format mcap --depth-images -o "$tmp/run.mcap" 2>"$tmp/export.txt" ||
  { cat "$tmp/export.txt"; fail "export of the replay: exit $?"; }
grep -q "row(s) before t = 0 (a replay's poses before its first depth frame) left out" \
  "$tmp/export.txt" || { cat "$tmp/export.txt"; fail "no note for the rows before t = 0"; }
if command -v node >/dev/null 2>&1; then
  node "$(dirname "$0")/../node/mcap_readback.mjs" "$tmp/run.mcap" "$tmp/run"
  code=$?
  [ $code = 0 ] || [ $code = 77 ] || fail "the replay's MCAP does not read back (exit $code)"
fi

# A run folder: a short forest flight, replayed. Its depth is rendered again from the
# folder's scene.yaml at the recorded true states, so the plans are the flight's up to the
# state the MPC starts from (the flight's estimate vs the logged true state, printed to 9
# digits): measured median |da| 0.016 m/s^2, max 0.28 (docs/replay.md); required: the same
# MPC jobs and a median below 0.1 m/s^2.
"$kestrel" run "$(dirname "$0")/../../executive/examples/forest.yaml" --forest-seed 1 --speed 7 \
  --duration 1.5 --out "$tmp/flight" -q --no-pictures >/dev/null 2>&1
[ -s "$tmp/flight/trajectory.csv" ] || fail "the forest flight wrote no trajectory.csv"
"$kestrel" replay "$tmp/flight" --out "$tmp/again" >"$tmp/out2.txt" 2>&1 || { cat "$tmp/out2.txt"; fail "run-folder replay: exit $?"; }
grep -q "^kestrel replay: run sequence: [0-9]* states played" "$tmp/out2.txt" || { cat "$tmp/out2.txt"; fail "no run summary line"; }
/usr/bin/python3 - "$tmp/flight/commands.csv" "$tmp/again/commands.csv" <<'PY' || fail "run-folder replay commands"
import csv, statistics, sys
flown = {r["t_s"]: r for r in csv.DictReader(open(sys.argv[1])) if r["source"] == "mpc"}
again = {r["t_s"]: r for r in csv.DictReader(open(sys.argv[2])) if r["source"] == "mpc"}
both = sorted(set(flown) & set(again))
d = [max(abs(float(flown[t][k]) - float(again[t][k])) for k in ("ax", "ay", "az")) for t in both]
print("replay: run folder: %d MPC commands flown, %d replayed, %d at the same times; |da| median %.4f max %.4f m/s^2"
      % (len(flown), len(again), len(both), statistics.median(d), max(d)))
sys.exit(0 if len(both) >= len(flown) - 1 and len(both) >= 30 and statistics.median(d) < 0.1 else 1)
PY

expect_2() {  # expect_2 MESSAGE ARGS...: exit 2 and MESSAGE on stderr
  local want=$1; shift
  "$kestrel" replay "$@" --out "$tmp/bad" >"$tmp/o" 2>"$tmp/e"
  local c=$?
  [ $c = 2 ] || { cat "$tmp/o" "$tmp/e"; fail "replay $*: exit $c (want 2)"; }
  grep -qF -- "$want" "$tmp/e" || { cat "$tmp/e"; fail "replay $*: no '$want'"; }
}
mkdir -p "$tmp/empty"
expect_2 "not a sequence: looked for depth.txt + groundtruth.txt" "$tmp/empty"
expect_2 "no such file or folder" "$tmp/absent"
expect_2 "--goal: expected 3 comma-separated numbers (got 2)" "$seq" --goal 1,2
expect_2 "--goal: not a number" "$seq" --goal 1,x,2
expect_2 "--depth, --pose, --camera-info: only for a bag" "$seq" --depth /d
touch "$tmp/x.bag"
expect_2 "a bag needs its topics: --depth TOPIC --pose TOPIC" "$tmp/x.bag"
rm "$tmp/flight/scene.yaml"
expect_2 "a run folder replays only with its scene.yaml" "$tmp/flight"
echo "replay: OK"
