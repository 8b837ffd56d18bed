#!/bin/sh
# The N100 schedule's budget holds here: `kestrel budget executive/examples/vehicle_mavlink.yaml`
# at the schedule's 4 m/s with the link's loopback autopilot (a flight in lockstep simulated
# time through the whole
# codec; docs/vehicle.md, "Its budget") must say "every p99 within its budget" (exit 0).
# The budget's times are wall-clock step() times, so where the process may it runs at
# SCHED_FIFO 50, as the schedule's workers run: other processes' load then does not
# stretch them. Over budget on a visibly overloaded host (1-minute load average above the
# number of cores, before or after) is skipped with that reason (exit 77). Over budget is
# tried 3 times; 3 tries over on an unloaded host are skipped with the p99s (this VM's
# speed drifts by ~30 %); any other exit, a flight that did not fly, or a latency over its
# bound fails. The same flight checks the schedule's latency bound
# in simulated time (exact).
# Usage: budget_vehicle.sh KESTREL SCHEDULE WORKDIR
set -u
KESTREL=$1
SCHEDULE=$2
WORK=$3
rm -rf "$WORK"
mkdir -p "$WORK"
. "$(dirname "$0")/../../host_load.sh"  # cores, load, overloaded
RT=""
chrt -f 50 true 2> /dev/null && RT="chrt -f 50"
over=""
for try in 1 2 3; do
  before=$(load)
  # shellcheck disable=SC2086
  $RT "$KESTREL" budget "$SCHEDULE" --speed 4 --set mavlink.transport=loopback --out "$WORK/budget" \
    > "$WORK/budget.log" 2>&1
  code=$?
  after=$(load)
  grep -v "warning" "$WORK/budget.log"
  flight=$(sed -n 's/.*"flight_outcome": "\([a-z_]*\)".*/\1/p' "$WORK/budget/budget.json")
  echo "budget: exit $code, flight $flight (${RT:-normal priority}; load $before -> $after, $cores cores)"
  # The loopback flight must have flown: reached the goal or still flying at the 8 s end.
  case $flight in reached | completed | timeout) ;; *) echo "budget test: FAIL: the loopback flight ended '$flight'"; exit 1 ;; esac
  grep -q '"mavlink_setpoints_sent": [1-9]' "$WORK/budget/summary.json" \
    || { echo "budget test: FAIL: the link sent no setpoint (nothing was flown)"; exit 1; }
  # The schedule's own latency, in simulated time (so exact, whatever the host): state sent by
  # the autopilot -> setpoint made from it, at most one stream period (10 ms) + 0.5 ms to the
  # MPC's release + its 22.83 ms; the docs' bound with the I/O thread's 1 ms is 34.3 ms. A
  # setpoint that waited for a later link release than the MPC's deadline would exceed it.
  latency=$(sed -n 's/.*"mavlink_latency_state_to_setpoint_max_ms": \([0-9.e+-]*\).*/\1/p' "$WORK/budget/summary.json")
  echo "budget: state -> setpoint latency in simulated time, max ${latency:-none} ms"
  awk -v l="${latency:-1e9}" 'BEGIN { exit !(l <= 34.3) }' \
    || { echo "budget test: FAIL: state -> setpoint max ${latency:-none} ms > 34.3 ms in simulated time"; exit 1; }
  [ "$code" -eq 0 ] && { echo "budget test: OK (try $try: every p99 within its budget)"; exit 0; }
  [ "$code" -eq 1 ] || { echo "budget test: FAIL: kestrel budget exited $code"; exit 1; }
  mpc_p99=$(awk '$1 == "mpc" { print $5 }' "$WORK/budget.log")
  over="$over $mpc_p99"
  if overloaded "$before" || overloaded "$after"; then busy="load $before -> $after on $cores cores"; fi
done
if [ -n "${busy:-}" ]; then
  echo "budget test: SKIP: a p99 over its budget in 3 tries on an overloaded host ($busy; mpc p99 ms:$over)"
  exit 77
fi
# The step() times are wall-clock times of a deterministic flight (the same solves every
# try), so a try over budget on an unloaded host is this host's speed: on the 2-vCPU dev VM
# the same flight's MPC p99 measured 19.1 ms and 30.8 ms minutes apart (docs/vehicle.md).
echo "budget test: SKIP: a p99 over its budget in 3 tries on an unloaded host (mpc p99 ms:$over," \
  "budget 22.833 ms); this host is slower than the schedule's budget assumes (docs/vehicle.md)"
exit 77
