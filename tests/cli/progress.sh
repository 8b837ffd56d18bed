#!/bin/sh
# The progress line of `kestrel run` and `kestrel budget`: on a terminal (a pseudo-terminal
# from util-linux `script`) one line, "S / D s simulated, Fx real time", rewritten in place
# (\r) at most twice a second and erased before the report; none when stderr is a pipe or
# with -q.
set -u
KESTREL=$1
ROOT=$2
OUT=$3
EXAMPLE=$ROOT/executive/examples/counter_30hz_500hz.yaml
rm -rf "$OUT"
mkdir -p "$OUT"
. "$ROOT/tests/cli/expect.sh"
command -v script >/dev/null 2>&1 || { echo "script (util-linux) not found: skipped"; exit 77; }

# on_terminal FILE command...: runs the command with stdout and stderr on a pseudo-terminal,
# what the terminal received in FILE.
on_terminal() {
  file=$1
  shift
  cmd=""
  for a in "$@"; do cmd="$cmd '$a'"; done
  script -qec "$cmd" /dev/null </dev/null >"$file" 2>&1
}
# progress_lines FILE: how many progress lines the terminal got.
progress_lines() { tr '\r' '\n' <"$1" | grep -c 's simulated, .* real time'; }

# Real clock, 1.5 s: the line is rewritten while the run goes on.
on_terminal "$OUT/run.tty" "$KESTREL" run "$EXAMPLE" --out "$OUT/run" --clock real --duration 1.5
n=$(progress_lines "$OUT/run.tty")
wall=$(sed -n 's/^  "wall_time_s": \([0-9.]*\),$/\1/p' "$OUT/run/summary.json")
echo "run: $n progress lines in ${wall:-?} s wall"
[ "$n" -ge 2 ] || { cat -v "$OUT/run.tty"; fail "run on a terminal: $n progress lines (expected >= 2)"; }
awk -v n="$n" -v w="${wall:-0}" 'BEGIN { exit !(n <= 2 * w + 2) }' ||
  fail "run on a terminal: $n progress lines in $wall s: more than 2 a second"
grep -q 'kestrel: counter_30hz_500hz: [0-9.]* / 1.5 s simulated, [0-9.]*x real time, [0-9]* deadline misses' \
  "$OUT/run.tty" || { cat -v "$OUT/run.tty"; fail "run: no 'S / 1.5 s simulated, Fx real time' line"; }
# The last progress line is erased (\r ESC[K) before the report (its table).
tr '\r' '\n' <"$OUT/run.tty" | grep -q "$(printf '^\033\\[Ktask ')" ||
  { cat -v "$OUT/run.tty"; fail "run: the report does not start on an erased line"; }

# Piped: the report only.
"$KESTREL" run "$EXAMPLE" --out "$OUT/pipe" --clock real --duration 1.5 2>&1 | cat >"$OUT/pipe.log"
grep -q 's simulated' "$OUT/pipe.log" && fail "run into a pipe printed progress"
grep -q "$(printf '\r')" "$OUT/pipe.log" && fail "run into a pipe printed a carriage return"
grep -q 'kestrel: counter_30hz_500hz: ' "$OUT/pipe.log" || { cat "$OUT/pipe.log"; fail "run into a pipe: no report"; }

# -q on a terminal: nothing.
on_terminal "$OUT/quiet.tty" "$KESTREL" run "$EXAMPLE" --out "$OUT/quiet" --duration 0.5 -q
[ -s "$OUT/quiet.tty" ] && { cat -v "$OUT/quiet.tty"; fail "run -q on a terminal printed something"; }

# budget: the progress of its recorded run, then the table.
on_terminal "$OUT/budget.tty" "$KESTREL" budget "$EXAMPLE" --duration 0.5 --out "$OUT/budget"
[ "$(progress_lines "$OUT/budget.tty")" -ge 1 ] || { cat -v "$OUT/budget.tty"; fail "budget on a terminal: no progress line"; }
grep -q 'kestrel budget: ' "$OUT/budget.tty" || fail "budget on a terminal: no report"
"$KESTREL" budget "$EXAMPLE" --duration 0.5 --out "$OUT/budget_pipe" 2>&1 | cat >"$OUT/budget_pipe.log"
grep -q 's simulated' "$OUT/budget_pipe.log" && fail "budget into a pipe printed progress"
grep -q 'kestrel budget: ' "$OUT/budget_pipe.log" || fail "budget into a pipe: no report"
on_terminal "$OUT/budget_quiet.tty" "$KESTREL" budget "$EXAMPLE" --duration 0.5 --out "$OUT/budget_q" -q
[ -s "$OUT/budget_quiet.tty" ] && { cat -v "$OUT/budget_quiet.tty"; fail "budget -q printed something"; }
[ -s "$OUT/budget_q/budget.json" ] || fail "budget -q wrote no budget.json"

[ "$failures" -eq 0 ] || { echo "$failures check(s) failed"; exit 1; }
echo "progress test: OK"
