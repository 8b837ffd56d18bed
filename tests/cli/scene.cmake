# `kestrel scene`: same seed -> byte-identical file; bad input -> exit 2 with a message.
set(_kestrel_scene_dir ${CMAKE_CURRENT_BINARY_DIR}/scene_cli)
add_test(NAME cli_scene_reproducible
  COMMAND bash -c "set -e; mkdir -p '${_kestrel_scene_dir}'; cd '${_kestrel_scene_dir}'; \
    for k in forest blocks rings pillars corridor; do \
      '$<TARGET_FILE:kestrel>' scene $k --seed 11 -o a_$k.yaml; \
      '$<TARGET_FILE:kestrel>' scene $k --seed 11 -o b_$k.yaml; cmp a_$k.yaml b_$k.yaml; \
      '$<TARGET_FILE:kestrel>' scene check a_$k.yaml; done; \
    '$<TARGET_FILE:kestrel>' scene forest --seed 11 --density 0.08 --length 80 --width 30 --radius-min 0.2 --radius-max 0.4 --branches -o c.yaml; \
    grep -q 'course 80 m x 30 m' c.yaml; grep -q 'type: capsule' c.yaml")
add_test(NAME cli_scene_bad_input
  COMMAND bash -c "cd '${CMAKE_CURRENT_BINARY_DIR}'; \
    out=$('$<TARGET_FILE:kestrel>' scene forest --seed 1 --radius-min -1 -o x.yaml 2>&1); rc=$?; \
    [ $rc -eq 2 ] && echo \"$out\" | grep -q 'radius-min must be > 0 (got -1)' || { echo \"rc=$rc $out\"; exit 1; }; \
    printf 'start: [0, 0, 1]\\ngoal: [5, 0, 1]\\nobstacles:\\n  - {type: sphere, center: [1, 0, 1], radius: -2}\\n' > bad_scene.yaml; \
    out=$('$<TARGET_FILE:kestrel>' scene check bad_scene.yaml 2>&1); rc=$?; \
    [ $rc -eq 2 ] && echo \"$out\" | grep -qF \"bad_scene.yaml:4: obstacle 0 (sphere): 'radius' must be > 0 (got -2)\" || { echo \"rc=$rc $out\"; exit 1; }")
if(EXISTS ${KESTREL_DATA_DIR}/env_forest/px4_forest.sdf)
  add_test(NAME cli_scene_import
    COMMAND bash -c "set -e; cd '${CMAKE_CURRENT_BINARY_DIR}'; \
      '$<TARGET_FILE:kestrel>' scene import '${KESTREL_DATA_DIR}/env_forest/px4_forest.sdf' -o px4.yaml | grep -q '30 obstacles'; \
      '$<TARGET_FILE:kestrel>' scene import '${KESTREL_DATA_DIR}/env_forest/aerial_gym_trees' --seed 2 -o trees.yaml; \
      '$<TARGET_FILE:kestrel>' scene check trees.yaml")
endif()
# `scene check` accepts a scene for `kestrel verify` only (no start/goal) and says so; such a
# scene is still checked (a bad radius fails), and one with only a start names what is missing.
add_test(NAME cli_scene_check_verify_only
  COMMAND bash -c "cd '${CMAKE_CURRENT_BINARY_DIR}'; \
    out=$('$<TARGET_FILE:kestrel>' scene check '${KESTREL_ROOT}/tests/cli/verify_scenes/vicon_room.yaml' 2>&1) || { echo \"$out\"; exit 1; }; \
    echo \"$out\" | grep -qF 'vicon_room.yaml: 1 obstacles (0 cylinders, 1 boxes, 0 spheres, 0 capsules, 0 meshes); verify-only: no start/goal' || { echo \"$out\"; exit 1; }; \
    printf 'start: [0, 0, 1]\\nobstacles:\\n  - {type: sphere, center: [1, 0, 1], radius: 0.5}\\n' > start_only.yaml; \
    out=$('$<TARGET_FILE:kestrel>' scene check start_only.yaml 2>&1) || { echo \"$out\"; exit 1; }; \
    echo \"$out\" | grep -qF 'start (0, 0, 1); verify-only: no goal' || { echo \"$out\"; exit 1; }; \
    printf 'obstacles:\\n  - {type: sphere, center: [1, 0, 1], radius: -2}\\n' > bad_verify_only.yaml; \
    out=$('$<TARGET_FILE:kestrel>' scene check bad_verify_only.yaml 2>&1); rc=$?; \
    [ $rc -eq 2 ] && echo \"$out\" | grep -qF \"bad_verify_only.yaml:2: obstacle 0 (sphere): 'radius' must be > 0 (got -2)\" || { echo \"rc=$rc $out\"; exit 1; }; \
    echo 'scene check verify-only: OK'")
set_tests_properties(cli_scene_check_verify_only PROPERTIES PASS_REGULAR_EXPRESSION "scene check verify-only: OK")
