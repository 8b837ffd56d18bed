#!/bin/sh
# Flies a fixed set of forest flights (seeds, speeds, noise, ablations) and prints the
# sha256 of each trajectory.csv and commands.csv, so two builds can be compared for
# byte-identical behaviour: run it with each build's kestrel and diff the outputs.
# commands.csv is hashed without its solve_ms column (wall-clock time, never repeatable).
# Usage: tools/reference_flights.sh KESTREL OUT_DIR
set -u
kestrel=$1
out=$2
root=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$out"
without_column() {  # NAME: a CSV on stdin without the column of that name
  awk -F, -v name="$1" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == name) skip = i }
    { line = ""; for (i = 1; i <= NF; i++) if (i != skip) line = line (line == "" ? "" : ",") $i; print line }'
}
fly() {  # NAME ARGS...
  name=$1; shift
  "$kestrel" run "$root/executive/examples/forest.yaml" -q --out "$out/$name" "$@" >/dev/null 2>&1
  rc=$?
  echo "$name rc=$rc trajectory.csv $(sha256sum < "$out/$name/trajectory.csv" | cut -c1-16)"
  echo "$name rc=$rc commands.csv $(without_column solve_ms < "$out/$name/commands.csv" | sha256sum | cut -c1-16)"
}
fly s1_v7 --forest-seed 1 --speed 7
fly s1000_v12 --forest-seed 1000 --speed 12
fly s1008_v7 --forest-seed 1008 --speed 7
fly s1001_v3_nearest --forest-seed 1001 --speed 3 --set mpc.nearest_count=1
fly s1003_v10 --forest-seed 1003 --speed 10
fly s2_v5_stereo --forest-seed 2 --speed 5 --noise stereo
fly s3_v7_nodetour --forest-seed 3 --speed 7 --set mpc.detour_enabled=false
