#!/bin/sh
# kestrel params and the command line's parameter checks: every plugin listed; a mistyped
# --set / --shared key is refused naming the command line and the closest name; a bad
# value blames the command line, not the schedule file; summary.json holds every
# parameter's effective value, the version and the commit.
set -u
KESTREL=$1
SCHEDULE=$2
OUT=$3
rm -rf "$OUT"
mkdir -p "$OUT"
. "$(dirname "$0")/expect.sh"

expect 0 "$KESTREL" params
for p in camera collision_monitor dynamics goal logger mavlink mpc perception; do
  grep -q "^$p (plugins/" "$OUT/log" || fail "kestrel params lacks plugin $p"
done
expect 0 "$KESTREL" params mpc
grep -Eq '^  nearest_count +3 +- +M nearest obstacle points per stage' "$OUT/log" ||
  { cat "$OUT/log"; fail "params mpc: nearest_count row"; }
grep -Eq '^  horizon_s +1.0 +s +T' "$OUT/log" || fail "params mpc: horizon_s row"
grep -Eq '^  ipopt.max_iter +10 ' "$OUT/log" || fail "params mpc: nested key"
expect 0 "$KESTREL" params dynamics
grep -Eq '^  plant.latency_s +0.02 +s ' "$OUT/log" || fail "params dynamics: the plant's nested keys"
expect 2 "$KESTREL" params mcp
expect_log "unknown plugin 'mcp'; did you mean mpc?"

# The issue's cases, on the forest flight (each fails before the flight starts).
expect 2 "$KESTREL" run "$SCHEDULE" --out "$OUT/x" --forest-seed 1 --shared speed=12
expect_log "command line: --shared speed: no task of this schedule takes this shared parameter; did you mean speed_mps or seed? (got 'speed=12')"
expect 2 "$KESTREL" run "$SCHEDULE" --out "$OUT/x" --forest-seed 1 --set mpc.nearest_cont=3
expect_log "command line: --set mpc.nearest_cont: unknown parameter of plugin 'mpc'; did you mean mpc.nearest_count?"
expect 2 "$KESTREL" run "$SCHEDULE" --out "$OUT/x" --forest-seed 1 --set mpc.nearest_count=abc
expect_log "command line (--set mpc.nearest_count=abc): mpc.nearest_count: must be a number (got 'abc')"
reject_log "forest.yaml"
expect 2 "$KESTREL" run "$SCHEDULE" --out "$OUT/x" --forest-seed 1 --set dynamics.plant.latncy_s=0.03
expect_log "unknown parameter of plugin 'dynamics'; did you mean dynamics.plant.latency_s?"

# A short flight: summary.json has every parameter with its effective value.
expect 1 "$KESTREL" run "$SCHEDULE" --out "$OUT/ok" --forest-seed 1 --duration 0.2 --quiet \
  --no-pictures --set mpc.nearest_count=4 --set dynamics.plant.latency_s=0.03
S=$OUT/ok/summary.json
node -e '
const s = JSON.parse(require("fs").readFileSync(process.argv[1], "utf8"));
const t = s.parameters.tasks;
const bad = [];
if (t.mpc.nearest_count !== 4) bad.push("mpc.nearest_count " + t.mpc.nearest_count);
if (t.mpc.horizon_s !== 1) bad.push("mpc.horizon_s (a default) " + t.mpc.horizon_s);
if (t.mpc.ipopt.max_iter !== 10) bad.push("mpc.ipopt.max_iter " + t.mpc.ipopt.max_iter);
if (t.mpc.speed_mps !== 7) bad.push("mpc.speed_mps (shared) " + t.mpc.speed_mps);
if (t.dynamics.plant.latency_s !== 0.03) bad.push("dynamics.plant.latency_s " + t.dynamics.plant.latency_s);
if (t.dynamics.plant.tau_thrust_s !== 0.03) bad.push("dynamics.plant.tau_thrust_s (a default) " + t.dynamics.plant.tau_thrust_s);
if (t.camera.width_px !== 640) bad.push("camera.width_px " + t.camera.width_px);
if (s.parameters.task_overrides.mpc.nearest_count !== 4) bad.push("task_overrides");
if (!/^0\.\d+\.\d+$/.test(s.kestrel_version)) bad.push("kestrel_version " + s.kestrel_version);
if (!/^([0-9a-f]{40}|unknown)$/.test(s.git_commit)) bad.push("git_commit " + s.git_commit);
if (typeof s.git_describe !== "string" || s.git_describe === "") bad.push("git_describe");
if (bad.length) { console.log("summary.json: " + bad.join("; ")); process.exit(1); }
' "$S" || fail "summary.json parameters"

if [ "$failures" -ne 0 ]; then
  echo "$failures check(s) failed"
  exit 1
fi
echo "params test: OK"
