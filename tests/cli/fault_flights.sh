#!/bin/sh
# Every fallback path in flight, driven by injected faults (executive/fault.hpp): each
# flight asserts the safe command the MPC (or the plant's watchdog) sent and the count of
# its reason. Simulated time, so every number here is deterministic.
#   silent perception (seeds 1 and 2): one obstacle snapshot at 1 s, then none. The MPC
#     brakes on the stale snapshot and the vehicle holds: never a collision.
#   silent MPC: its command output frozen at 2 s; the plant's watchdog brakes to a hover.
#   still_colliding: d_s so large every plan through the forest passes too close: brakes.
#   solve_fail round 2 / 3: that re-query round fails, the previous round's plan is kept
#     (no fallback).
#   nonfinite_solution once at 2 s: that one job brakes (solver_failed), the flight goes on.
#   nan in the state estimate for 0.1 s: the MPC brakes on each NaN state (bad_state).
#   delayed perception (150 ms, past the staleness limit): a stale_snapshot brake at each
#     MPC job, hold;
#     50 ms (within it): the flight goes on.
#   delayed perception with the default map pool: frames skipped on a dry pool, counted and
#   logged, then every map back once the delay ends;
#   delayed commands (150 ms): the plant's watchdog brakes to a hover.
#   the MPC's obstacle input killed for 0.5 s: a no_snapshot brake on each of its jobs.
#   the true state at 1e20 m or NaN once: the collision monitor ends the run as diverged
#     (never a false contact).
# Usage: fault_flights.sh KESTREL SCHEDULE WORKDIR
set -u
KESTREL=$1
SCHEDULE=$2
WORK=$3
fail() { echo "fault flights: FAIL: $*"; exit 1; }
rm -rf "$WORK"
mkdir -p "$WORK"
fly() {  # NAME ARGS...: runs a flight; its exit code in $code
  name=$1
  shift
  "$KESTREL" run "$SCHEDULE" --no-pictures -q --out "$WORK/$name" "$@" > "$WORK/$name.log" 2>&1
  code=$?
  [ -s "$WORK/$name/summary.json" ] || { cat "$WORK/$name.log"; fail "$name: no summary.json"; }
}
report() {  # NAME KEY: an integer a plugin reported in summary.json (0 when absent)
  v=$(grep -o "\"$2\": [0-9]*" "$WORK/$1/summary.json" | head -1 | sed 's/.*: //')
  echo "${v:-0}"
}
flight_outcome() {  # NAME
  sed -n '/"flight": {/,$ s/^ *"outcome": "\([a-z_]*\)".*/\1/p' "$WORK/$1/summary.json" | head -1
}
last_speed() {  # NAME: |v| of the last trajectory row
  tail -1 "$WORK/$1/trajectory.csv" | awk -F, '{ printf "%.4f", sqrt($9 * $9 + $10 * $10 + $11 * $11) }'
}
commands_where() {  # NAME AWK-CONDITION: commands.csv rows (after the header) matching it
  awk -F, "NR > 1 && ($2)" "$WORK/$1/commands.csv" | wc -l
}

# ---- silent perception: brake and hold, never a collision ----
for seed in 1 2; do
  n=silent_perception_$seed
  fly $n --forest-seed $seed --speed 7 --duration 10 \
    --fault drop@perception.obstacles,until_s=1.0 --fault freeze@perception.obstacles,from_s=1.02
  outcome=$(flight_outcome $n)
  [ "$outcome" != collision ] || fail "$n: collided"
  [ "$outcome" = timeout ] || fail "$n: outcome $outcome (expected timeout: holding, not at the goal)"
  stale=$(report $n mpc_fallback_stale_snapshot)
  [ "$stale" -gt 250 ] || fail "$n: $stale stale_snapshot brakes (expected nearly every job after 1.1 s)"
  planned=$(commands_where $n '$11 == "none"')
  [ "$planned" -ge 1 ] && [ "$planned" -le 4 ] || fail "$n: $planned planned commands (expected the few from the one snapshot)"
  # After the snapshot went stale every command is a brake with that reason.
  late=$(commands_where $n '$1 > 1.2 && !($6 == "brake" && $11 == "stale_snapshot")')
  [ "$late" -eq 0 ] || fail "$n: $late commands after 1.2 s that are not a stale_snapshot brake"
  speed=$(last_speed $n)
  awk -v v="$speed" 'BEGIN { exit !(v < 0.05) }' || fail "$n: still moving at the end ($speed m/s)"
  echo "$n: $outcome, $stale stale_snapshot brakes, $planned planned commands, final speed $speed m/s"
done

# The plant's command watchdog held: no collision, exactly one lapse of the MPC's commands,
# failsafe jobs strictly between MIN and MAX, and a hover at the end.
# Usage: expect_command_watchdog NAME MIN MAX
expect_command_watchdog() {
  [ "$(flight_outcome "$1")" != collision ] || fail "$1: collided"
  timeouts=$(report "$1" command_timeouts)
  [ "$timeouts" -eq 1 ] || fail "$1: $timeouts command timeouts (expected 1 lapse)"
  failsafe=$(report "$1" failsafe_jobs)
  [ "$failsafe" -gt "$2" ] && [ "$failsafe" -lt "$3" ] || fail "$1: $failsafe failsafe jobs"
  speed=$(last_speed "$1")
  awk -v v="$speed" 'BEGIN { exit !(v < 0.05) }' || fail "$1: still moving at the end ($speed m/s)"
  echo "$1: $timeouts command timeout, $failsafe failsafe jobs, final speed $speed m/s"
}

# ---- silent MPC: the plant's command watchdog ----
n=silent_mpc
fly $n --forest-seed 1 --speed 7 --duration 5 --fault freeze@mpc.command,from_s=2.0
# 500 Hz from ~2.1 s (the last command plus max_command_age_s 0.1) to 5 s: ~1440 jobs.
expect_command_watchdog $n 1350 1500

# ---- still_colliding: the plan is never clear enough ----
n=still_colliding
fly $n --forest-seed 1 --speed 7 --duration 6 --set mpc.safe_distance_m=3.0
[ "$(flight_outcome $n)" != collision ] || fail "$n: collided"
colliding=$(report $n mpc_fallback_still_colliding)
rows=$(commands_where $n '$11 == "still_colliding"')
[ "$colliding" -gt 0 ] || fail "$n: no still_colliding fallback"
# The logger may miss the last command (committed after its last job at the run's end).
[ "$rows" -le "$colliding" ] && [ "$rows" -ge $((colliding - 1)) ] \
  || fail "$n: $rows still_colliding rows, $colliding counted"
wrong=$(commands_where $n '$11 == "still_colliding" && $6 != "brake"')
[ "$wrong" -eq 0 ] || fail "$n: $wrong still_colliding commands that are not a brake"
echo "$n: $colliding still_colliding brakes"

# ---- solve_fail in round 2: the round-1 plan is kept ----
n=solve_fail_round2
fly $n --forest-seed 1 --speed 7 --fault solve_fail@mpc,round=2
[ "$code" -eq 0 ] || fail "$n: exit $code (expected the flight to reach its goal on round-1 plans)"
kept=$(commands_where $n '$8 == 2 && $11 == "none" && $6 == "mpc" && $12 != 0 && $12 != 1')
[ "$kept" -gt 0 ] || fail "$n: no step whose failed round 2 kept the round-1 plan"
more=$(commands_where $n '$8 > 2')
[ "$more" -eq 0 ] || fail "$n: $more steps went on past the failed round"
failed=$(report $n mpc_fallback_solver_failed)
[ "$failed" -eq 0 ] || fail "$n: $failed solver_failed brakes (round 1 never failed)"
echo "$n: reached; $kept steps kept their round-1 plan"

# ---- solve_fail in round 3: the round-2 plan is kept (round 3 happens only when every
# change of the nearest points is re-queried: requery_tolerance_m 0) ----
n=solve_fail_round3
fly $n --forest-seed 1 --speed 7 --set mpc.requery_tolerance_m=0 --fault solve_fail@mpc,round=3
[ "$code" -eq 0 ] || fail "$n: exit $code (expected the flight to reach its goal on round-2 plans)"
kept=$(commands_where $n '$8 == 3 && $11 == "none" && $6 == "mpc" && $12 != 0 && $12 != 1')
[ "$kept" -gt 0 ] || fail "$n: no step whose failed round 3 kept the round-2 plan"
failed=$(report $n mpc_fallback_solver_failed)
[ "$failed" -eq 0 ] || fail "$n: $failed solver_failed brakes (rounds 1 and 2 never failed)"
echo "$n: reached; $kept steps kept their round-2 plan"

# ---- a non-finite Ipopt solution, once ----
n=nonfinite
fly $n --forest-seed 1 --speed 7 --fault nonfinite_solution@mpc,at_s=2.0
[ "$code" -eq 0 ] || fail "$n: exit $code (one braked step must not end the flight)"
failed=$(report $n mpc_fallback_solver_failed)
[ "$failed" -eq 1 ] || fail "$n: $failed solver_failed fallbacks (expected 1)"
row=$(awk -F, 'NR > 1 && $11 == "solver_failed" { print $1 "," $6 }' "$WORK/$n/commands.csv")
case "$row" in
  2.008*,brake | 2.04*,brake) ;;
  *) fail "$n: the solver_failed command is '$row' (expected a brake at the first MPC job after 2 s)" ;;
esac
grep -q '"fault": "nonfinite_solution@mpc", "fired": 1' "$WORK/$n/summary.json" \
  || grep -A1 '"fault": "nonfinite_solution@mpc"' "$WORK/$n/summary.json" | grep -q '"fired": 1' \
  || fail "$n: summary.json does not count the fault once"
echo "$n: reached; one brake at $row"

# ---- NaN in the state estimate for 0.1 s: the MPC brakes on each NaN state it reads ----
n=nan_state
fly $n --forest-seed 1 --speed 7 --fault nan@dynamics.estimate,from_s=2.0,until_s=2.1
[ "$code" -eq 0 ] || fail "$n: exit $code (a few braked steps must not end the flight)"
bad=$(report $n mpc_fallback_bad_state)
# MPC releases at 2.008, 2.041 and 2.075 s read an estimate committed in [2.0, 2.1).
[ "$bad" -eq 3 ] || fail "$n: $bad bad_state fallbacks (expected 3)"
wrong=$(commands_where $n '$11 == "bad_state" && $6 != "brake"')
[ "$wrong" -eq 0 ] || fail "$n: a bad_state command that is not a brake"
echo "$n: reached; $bad bad_state brakes"

# ---- perception's snapshots delayed 150 ms from 2 s (> max_snapshot_age_s 0.1): every one
# reaches the MPC too old, it brakes on each and the vehicle holds. The held snapshots keep
# their pool slots: a pool of 12 lets perception go on publishing every frame. ----
n=delayed_perception
fly $n --forest-seed 1 --speed 7 --duration 5 --set perception.map_pool_size=12 \
  --fault delay@perception.obstacles,delay_ms=150,from_s=2.0
[ "$(flight_outcome $n)" = timeout ] || fail "$n: outcome $(flight_outcome $n) (expected timeout: holding)"
grep -A1 '"fault": "delay@perception.obstacles"' "$WORK/$n/summary.json" | grep -q '"fired": 90' \
  || fail "$n: the delay did not fire at each of the 90 perception commits in [2, 5) s"
stale=$(report $n mpc_fallback_stale_snapshot)
# The MPC's releases 2.075 .. 4.975 s: the last snapshot on time (1.975 s) is then too old
# and every later one arrives 150 ms late.
[ "$stale" -eq 88 ] || fail "$n: $stale stale_snapshot brakes (expected 88)"
late=$(commands_where $n '$1 > 2.05 && !($6 == "brake" && $11 == "stale_snapshot")')
[ "$late" -eq 0 ] || fail "$n: $late commands after 2.05 s that are not a stale_snapshot brake"
speed=$(last_speed $n)
awk -v v="$speed" 'BEGIN { exit !(v < 0.05) }' || fail "$n: still moving at the end ($speed m/s)"
echo "$n: $stale stale_snapshot brakes, final speed $speed m/s"

# ---- the same delay with perception's default pool of 6 maps, for 0.5 s: the held
# snapshots (5 in the delay line, the channel's and the MPC's) leave no free map, so
# perception skips frames, counted and logged; the MPC brakes on the stale ones. Once the
# delay ends every map comes back (a delivered value leaves the delay line) and the flight
# goes on to the goal: a half-second fault never dries the pool for the rest of the run. ----
n=delayed_perception_pool
fly $n --forest-seed 1 --speed 7 --fault delay@perception.obstacles,delay_ms=150,from_s=2.0,until_s=2.5
[ "$code" -eq 0 ] || fail "$n: exit $code, outcome $(flight_outcome $n) (expected reached)"
dry=$(report $n perception.map_pool_exhausted)
[ "$dry" -ge 1 ] && [ "$dry" -le 30 ] || fail "$n: $dry frames skipped on a dry pool (expected 1-30, during the delay)"
grep -q "every obstacle map is still held by readers; frame skipped" "$WORK/$n.log" \
  || fail "$n: the skipped frames were not logged"
late=$(commands_where $n '$1 > 2.1 && $1 < 2.5 && !($6 == "brake" && $11 == "stale_snapshot")')
[ "$late" -eq 0 ] || fail "$n: $late commands in (2.1, 2.5) s that are not a stale_snapshot brake"
planned=$(commands_where $n '$1 > 2.7 && $11 == "none"')
[ "$planned" -ge 100 ] || fail "$n: $planned planned commands after 2.7 s (expected the MPC back on fresh maps)"
echo "$n: reached; $dry frames skipped on a dry pool during the delay, $planned planned commands after it"

# ---- the same delay of 50 ms stays inside the limit: the flight goes on to the goal ----
n=delayed_perception_50ms
fly $n --forest-seed 1 --speed 7 --fault delay@perception.obstacles,delay_ms=50,from_s=2.0
[ "$code" -eq 0 ] || fail "$n: exit $code (a 50 ms delay is within max_snapshot_age_s 0.1)"
stale=$(report $n mpc_fallback_stale_snapshot)
[ "$stale" -eq 0 ] || fail "$n: $stale stale_snapshot brakes (expected none)"
echo "$n: reached, no stale snapshot"

# ---- the MPC's commands delayed 150 ms from 2 s (> max_command_age_s 0.1): the plant's
# watchdog treats each as none and brakes to a hover ----
n=delayed_command
fly $n --forest-seed 1 --speed 7 --duration 4 --fault delay@mpc.command,delay_ms=150,from_s=2.0
# 500 Hz from ~2.1 s (the last command on time plus 0.1 s) to 4 s: ~950 jobs.
expect_command_watchdog $n 900 980

# ---- the MPC's obstacle input cut for 0.5 s: it brakes on each job (no_snapshot) ----
n=killed_input
fly $n --forest-seed 1 --speed 7 --fault kill_input@mpc.obstacles,from_s=2.0,until_s=2.5
[ "$code" -eq 0 ] || fail "$n: exit $code (0.5 s of braking must not end the flight)"
# MPC releases 2.008 + k / 30 s in [2.0, 2.5): 15 (one more no_snapshot at 0.008 s, before
# the first snapshot).
cut=$(commands_where $n '$1 >= 2.0 && $1 < 2.5 && $11 == "no_snapshot" && $6 == "brake"')
[ "$cut" -eq 15 ] || fail "$n: $cut no_snapshot brakes in [2, 2.5) s (expected 15)"
none=$(report $n mpc_fallback_no_snapshot)
[ "$none" -eq 16 ] || fail "$n: $none no_snapshot fallbacks counted (expected 15 + 1 at start)"
grep -A1 '"fault": "kill_input@mpc.obstacles"' "$WORK/$n/summary.json" | grep -q '"fired": 15' \
  || fail "$n: summary.json does not count the 15 cut jobs"
echo "$n: reached; $cut no_snapshot brakes"

# ---- the true state at 1e20 m (and NaN) once at 2 s: the collision monitor cannot check
# it (FCL gave a false contact there) and ends the run as diverged, never as a collision ----
for v in 1e20 nan; do
  n=true_state_$v
  if [ $v = nan ]; then value=; else value=,value=$v; fi
  fly $n --forest-seed 1 --speed 7 --duration 4 --fault nan@dynamics.true_state,at_s=2.0$value
  [ "$code" -eq 1 ] || fail "$n: exit $code (expected 1)"
  [ "$(flight_outcome $n)" = diverged ] || fail "$n: outcome $(flight_outcome $n) (expected diverged)"
  [ "$(report $n contact)" -eq 0 ] || fail "$n: a contact was reported"
  [ "$(report $n unchecked_states)" -eq 1 ] || fail "$n: $(report $n unchecked_states) unchecked states (expected 1)"
  grep -Eq '"first_unchecked_t_s": 2(\.0*)?,' "$WORK/$n/summary.json" || fail "$n: the unchecked state is not the one at 2 s"
  # The path is measured up to the last finite state (1.998 s), never through the 1e20 m one.
  grep -q '"path_measured_until_s": 1.998,' "$WORK/$n/summary.json" || fail "$n: no path_measured_until_s 1.998"
  flown=$(sed -n '/"flight": {/,$ s/^ *"distance_m": \([0-9.e+-]*\),/\1/p' "$WORK/$n/summary.json" | head -1)
  awk -v d="$flown" 'BEGIN { exit !(d > 5 && d < 20) }' || fail "$n: $flown m flown (expected 5-20 m in 2 s at <= 7 m/s)"
  grep -q 'm/s (up to the last finite state, at 1.998 s)' "$WORK/$n.log" || fail "$n: the console line does not say where the path stops"
  echo "$n: diverged at 2 s, no contact, $flown m flown up to 1.998 s"
done

# ---- bad fault specs: exit 2 with the spec named ----
"$KESTREL" run "$SCHEDULE" --forest-seed 1 --out "$WORK/bad" -q --fault bogus@mpc > "$WORK/bad.log" 2>&1
[ $? -eq 2 ] || fail "an unknown plugin fault must exit 2"
grep -q "implements no fault 'bogus'" "$WORK/bad.log" || { cat "$WORK/bad.log"; fail "message for an unknown fault"; }
"$KESTREL" run "$SCHEDULE" --forest-seed 1 --out "$WORK/bad" -q --fault drop@mpc.nothing > "$WORK/bad.log" 2>&1
[ $? -eq 2 ] || fail "a fault on a missing port must exit 2"
grep -q "mpc.nothing is no connected output port" "$WORK/bad.log" || { cat "$WORK/bad.log"; fail "message for a missing port"; }
echo "fault flights: OK"
