#!/usr/bin/env bash
# Bounded inputs end to end (issue "Hardening", items 4-7): every case here crashed, hung,
# overflowed or lied before; now each is refused with exit 2 and a message naming file,
# line and key (or, for a cut last line, read with a note). Inputs too big to keep in the
# repo are written at run time into a temporary folder.
#   hardening.sh KESTREL SOURCE_DIR
set -u
kestrel=$1
src=$2
data=$src/tests/cli/hardening_data
vd=$src/tests/cli/verify_data
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
cases=0

# expect NAME CODE REGEX -- COMMAND...: exit code CODE and REGEX in stdout+stderr.
expect() {
  local name=$1 code=$2 regex=$3
  shift 4
  cases=$((cases + 1))
  local out rc
  out=$(timeout "${HARDENING_TIMEOUT:-120}" "$@" 2>&1)
  rc=$?
  if [ "$rc" != "$code" ] || ! tr "\n" " " <<<"$out" | grep -Eq -- "$regex"; then
    echo "FAIL $name: exit $rc (want $code), output must match: $regex"
    echo "$out" | head -20 | sed 's/^/    /'
    failures=$((failures + 1))
  else
    echo "ok   $name"
  fi
}

run_dir=$tmp/runs
post=$vd/post.yaml
tum_ok=$vd/hit.tum

# --- scene coordinates (SIGSEGV in FCL, libccd assertion, a false report) ------------
expect cylinder_z_1e300_verify 2 "cylinder_1e300\.yaml:5: obstacle 0 \(cylinder\): 'center' must hold numbers within \+-1e\+06" -- \
  "$kestrel" verify "$tum_ok" --scene "$data/cylinder_1e300.yaml"
expect cylinder_z_1e300_run 2 "cylinder_1e300\.yaml:5: obstacle 0 \(cylinder\): 'center' must hold numbers within" -- \
  "$kestrel" run "$src/executive/examples/forest.yaml" --scene "$data/cylinder_1e300.yaml" --duration 0.2 --out "$run_dir/a" --quiet
expect two_obstacles_one_huge 2 "two_obstacles_one_huge\.yaml:7: obstacle 1 \(sphere\): 'center' must hold numbers within" -- \
  "$kestrel" verify "$tum_ok" --scene "$data/two_obstacles_one_huge.yaml"
expect huge_radius 2 "huge_radius\.yaml:5: obstacle 0 \(sphere\): 'radius' must be within" -- \
  "$kestrel" verify "$tum_ok" --scene "$data/huge_radius.yaml"
expect obj_vertex_1e308_scale_2 2 "huge_vertex\.obj:2: not a finite number within \+-1e30 \(got '1e308'\)" -- \
  "$kestrel" verify "$tum_ok" --scene "$data/mesh_huge_vertex.yaml"
expect obj_vertex_beyond_after_scale 2 "mesh_scaled_out\.yaml:5: obstacle 0 \(mesh\): 'path' vertex 1 lies beyond \+-1e\+06 m after" -- \
  "$kestrel" verify "$tum_ok" --scene "$data/mesh_scaled_out.yaml"

# --- trajectory positions and spans ---------------------------------------------------
expect tum_position_1e155 2 "position_1e155\.tum:3: column 2 \(tx\): must be within \+-1e6 \(got '1e155'\)" -- \
  "$kestrel" verify "$data/position_1e155.tum" --scene "$post"
expect tum_position_1e20 2 "position_1e20\.tum:2: column 4 \(tz\): must be within \+-1e6" -- \
  "$kestrel" verify "$data/position_1e20.tum" --scene "$post"
expect tum_span_9e9_s 2 "span_9e9\.tum:3: the trajectory spans more than 1e7 s" -- \
  "$kestrel" verify "$data/span_9e9.tum" --scene "$post"
expect euroc_span_int64 2 "span_int64\.euroc\.csv:3: the trajectory spans more than 1e7 s" -- \
  "$kestrel" verify "$data/span_int64.euroc.csv" --scene "$post"

# --- flags -------------------------------------------------------------------------------
expect radius_inf 2 "--radius must be a finite number in \[0, 1e6\] m \(got inf\)" -- \
  "$kestrel" verify "$tum_ok" --scene "$post" --radius inf
expect closest_int_max 2 "--closest must be in \[1, 1000\] \(got 2147483647\)" -- \
  "$kestrel" verify "$tum_ok" --scene "$post" --closest 2147483647
expect workers_100000 2 "--workers: must be in \[1, 256\] \(got 100000\)" -- \
  "$kestrel" run "$src/executive/examples/counter_30hz_500hz.yaml" --workers 100000 --out "$run_dir/b" --quiet
expect duration_flag_1e10 2 "--duration: must be > 0 and <= 1e7 s \(got 10000000000\)" -- \
  "$kestrel" run "$src/executive/examples/counter_30hz_500hz.yaml" --duration 1e10 --out "$run_dir/c" --quiet
expect eval_jobs_100000 2 "--jobs: must be in \[1, 256\] \(got 100000\)" -- \
  "$kestrel" eval --jobs 100000 --trials 1 --out "$run_dir/k"
expect budget_duration_1e10 2 "--duration: must be > 0 and <= 1e7 s" -- \
  "$kestrel" budget "$src/executive/examples/counter_30hz_500hz.yaml" --duration 1e10 --out "$run_dir/l"

# --- schedules -----------------------------------------------------------------------------
expect schedule_duration_1e10 2 "duration_1e10\.yaml:3: duration_s: must be <= 1e\+07 s \(got 1e10\)" -- \
  "$kestrel" run "$data/duration_1e10.yaml" --out "$run_dir/d" --quiet
expect schedule_rate_1e-10 2 "rate_1e-10\.yaml:7: tasks\[0\]\.rate_hz: must be >= 1e-07 s .*\(got 1e-10\)" -- \
  "$kestrel" run "$data/rate_1e-10.yaml" --out "$run_dir/e" --quiet
expect schedule_non_scalar_key 2 "non_scalar_key\.yaml:4: a map key must be a plain value \(got a list\)" -- \
  "$kestrel" run "$data/non_scalar_key.yaml" --out "$run_dir/f" --quiet
expect schedule_duplicate_speed 2 "duplicate_speed\.yaml:[0-9]+: key 'speed_mps' given twice \(first at line [0-9]+\)" -- \
  "$kestrel" run "$data/duplicate_speed.yaml" --speed 3 --out "$run_dir/g" --quiet
expect scene_duplicate_radius 2 "duplicate_radius\.yaml:5: key 'radius' given twice \(first at line 5\)" -- \
  "$kestrel" verify "$tum_ok" --scene "$data/duplicate_radius.yaml"
expect set_duplicate_key 2 "--set a\.b:1: key 'x' given twice \(first at line 1\)" -- \
  "$kestrel" run "$src/executive/examples/counter_30hz_500hz.yaml" --set "fast_source.a.b={x: 1, x: 2}" --out "$run_dir/h" --quiet

expect logger_ring_capacity_1e18 2 "logger\.trajectory_ring_capacity: must be in \[2, 16777216\] \(got 1000000000000000000\)" -- \
  "$kestrel" run "$src/executive/examples/forest.yaml" --forest-seed 1 --duration 0.2 --set logger.trajectory_ring_capacity=1000000000000000000 --out "$run_dir/i" --quiet
expect camera_width_beyond_int 2 "camera\.width_px: must be in \[1, 8192\] \(got 1e\+11\)" -- \
  "$kestrel" run "$src/executive/examples/forest.yaml" --forest-seed 1 --duration 0.2 --set camera.width_px=99999999999 --out "$run_dir/j" --quiet

# --- resources ------------------------------------------------------------------------------
head -c 4000000 /dev/zero | tr '\0' '[' >"$tmp/brackets.yaml"
expect yaml_4mb_of_brackets 2 "brackets\.yaml:1: YAML nested deeper than 64 levels \(refused before parsing\)" -- \
  "$kestrel" verify "$tum_ok" --scene "$tmp/brackets.yaml"
head -c 70000000 /dev/zero | tr '\0' '#' >"$tmp/big.yaml"
expect yaml_over_size_limit 2 "big\.yaml: 70000000 bytes, more than the 67108864 a scene file may have" -- \
  "$kestrel" verify "$tum_ok" --scene "$tmp/big.yaml"

# --- a killed run's cut last line ----------------------------------------------------------
mkdir -p "$tmp/cut_run"
cp "$vd/run_clean/scene.yaml" "$tmp/cut_run/"
cp "$vd/run_clean/trajectory.csv" "$tmp/cut_run/"
printf '2.100,21.0' >>"$tmp/cut_run/trajectory.csv"
expect verify_run_dir_cut_last_line 0 "CLEAN.*\(kestrel, 21 samples.*note: last line 23 is cut \(no newline: a killed run\); skipped \(the 21 rows" -- \
  "$kestrel" verify "$tmp/cut_run"

# --- meshes (assimp: SIGABRT, SIGSEGV, a hang) -----------------------------------------------
expect mesh_off_by_extension 2 "face_never_comes\.off: mesh format '\.off' is not accepted \(OBJ and STL only" -- \
  "$kestrel" verify "$tum_ok" --scene "$data/mesh_off.yaml"
expect mesh_off_named_obj 2 "off_content\.obj:1: unknown OBJ statement 'OFF'" -- \
  "$kestrel" verify "$tum_ok" --scene "$data/mesh_off_as_obj.yaml"
expect mesh_ply_cut_header 2 "ply_cut\.ply: mesh format '\.ply' is not accepted" -- \
  "$kestrel" verify "$tum_ok" --scene "$data/mesh_ply.yaml"
expect mesh_ply_named_stl 2 "ply_content\.stl: neither an ASCII STL" -- \
  "$kestrel" verify "$tum_ok" --scene "$data/mesh_ply_as_stl.yaml"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\x00\xff\xfe garbage \x01\x02\nf 1 2 3\n' >"$tmp/garbage.obj"
printf 'start: [0, 0, 1]\ngoal: [20, 0, 1]\nobstacles:\n  - {type: mesh, path: garbage.obj}\n' >"$tmp/garbage.yaml"
expect mesh_garbage_after_vertex 2 "garbage\.obj:3: not a text mesh file \(control byte 0\)" -- \
  "$kestrel" verify "$tum_ok" --scene "$tmp/garbage.yaml"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n' >"$tmp/index.obj"
printf 'start: [0, 0, 1]\ngoal: [20, 0, 1]\nobstacles:\n  - {type: mesh, path: index.obj}\n' >"$tmp/index.yaml"
expect mesh_face_index_out_of_range 2 "index\.obj:4: face index 9 names no vertex \(3 declared so far\)" -- \
  "$kestrel" verify "$tum_ok" --scene "$tmp/index.yaml"
expect mesh_stl_ascii_reads 0 "CLEAN.*\(1 obstacle \+ ground plane\)" -- \
  "$kestrel" verify "$vd/beside.euroc.csv" --scene "$data/mesh_stl.yaml"

# --- URDF / SDF --------------------------------------------------------------------------------
python3 - "$tmp" <<'PY'
import sys
d = sys.argv[1]
# 100k nested elements: overflowed the stack of the recursive reader.
with open(d + "/deep.urdf", "w") as f:
    f.write('<robot name="deep"><link name="a"><collision><geometry><sphere radius="1"/></geometry></collision></link>')
    f.write("<x>" * 100000 + "</x>" * 100000)
    f.write("</robot>\n")
# ~3 MB over many lines: line() recounted from the start at every element (800 KB took 47 s).
with open(d + "/long.urdf", "w") as f:
    f.write('<robot name="long">\n')
    for i in range(30000):
        f.write('<link name="l%d">\n <collision>\n  <origin xyz="%d 0 0"/>\n  <geometry><sphere radius="0.1"/></geometry>\n </collision>\n</link>\n' % (i, i % 1000))
    for i in range(1, 30000):
        f.write('<joint name="j%d" type="fixed"><parent link="l%d"/><child link="l%d"/><origin xyz="0 0 0.001"/></joint>\n' % (i, i - 1, i))
    f.write("<bad>\n</robot>\n")
PY
expect urdf_100k_nested 0 "deep\.yaml: 1 obstacles \(0 cylinders, 0 boxes, 1 spheres" -- \
  "$kestrel" scene import "$tmp/deep.urdf" -o "$tmp/deep.yaml"
expect urdf_3mb_linear_lines 2 "long\.urdf:[0-9]{6}: XML: </robot> closes <bad>" -- \
  "$kestrel" scene import "$tmp/long.urdf" -o "$tmp/long.yaml"
mkdir -p "$tmp/trees"
cp "$data/tree.urdf" "$tmp/trees/tree_1.urdf"
cp "$data/tree.urdf" "$tmp/trees/tree_99999999999999999999.urdf"
expect urdf_folder_huge_number_name 0 "trees\.yaml: [0-9]+ obstacles" -- \
  "$kestrel" scene import "$tmp/trees" -o "$tmp/trees.yaml"
expect urdf_number_beyond_limit 2 "huge_origin\.urdf:3: origin xyz: expected 3 finite numbers within \+-1e6 \(got '0 0 1e300'\)" -- \
  "$kestrel" scene import "$data/huge_origin.urdf" -o "$tmp/huge.yaml"

echo "$((cases - failures)) of $cases cases pass"
[ "$failures" = 0 ]
