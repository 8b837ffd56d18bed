#!/bin/sh
# tools/bench_compare.py on two tiny `make bench` folders (bench_compare/old, new): the
# exact table of expected.txt (medians and nearest-rank p99s worked out by hand: BM_A old
# repetitions 10 11 12 13 30 us -> 12 / 30 us, new 15..60 us -> 17 / 60 us, ratios 1.417
# and 2.000; an aggregates-only suite gives its median and no p99; budget.json tasks by
# median_ms / p99_ms; benchmarks in one folder only are listed), and exit 2 naming the
# file for a folder with a broken JSON file.
set -u
ROOT=$1
OUT=$2
HERE=$ROOT/tests/cli/bench_compare
rm -rf "$OUT"
mkdir -p "$OUT/broken"
. "$ROOT/tests/cli/expect.sh"
command -v python3 >/dev/null 2>&1 || { echo "python3 not found: skipped"; exit 77; }
cd "$HERE" || exit 1
expect 0 python3 "$ROOT/tools/bench_compare.py" old new
cmp -s "$OUT/log" expected.txt || { diff expected.txt "$OUT/log"; fail "the comparison differs from expected.txt"; }
printf '{"context": {}, "benchmarks": [' >"$OUT/broken/bench_cut.json"
expect 2 python3 "$ROOT/tools/bench_compare.py" old "$OUT/broken"
expect_log "bench_compare: $OUT/broken/bench_cut.json: "
expect 2 python3 "$ROOT/tools/bench_compare.py" old "$OUT/missing"
expect_log "bench_compare: $OUT/missing: not a folder"
[ "$failures" -eq 0 ] || { echo "$failures check(s) failed"; exit 1; }
echo "bench compare test: OK"
