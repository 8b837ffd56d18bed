# `kestrel verify` end to end: exit 0 clean, 1 contact, 2 bad input, with the messages.
# Runs ${CMAKE_BINARY_DIR}/kestrel (ctest runs after the build). Data: tests/cli/verify_data.
if(TARGET kestrel AND TARGET kestrel_scene)
  set(_vd ${CMAKE_CURRENT_LIST_DIR}/verify_data)
  function(kestrel_verify_cli_test name code args)
    cmake_parse_arguments(ARG "" "OUT;ERR" "" ${ARGN})
    set(defs -DKESTREL=${CMAKE_BINARY_DIR}/kestrel -DARGS=${args} -DEXPECT_CODE=${code})
    if(ARG_OUT)
      list(APPEND defs -DEXPECT_OUT=${ARG_OUT})
    endif()
    if(ARG_ERR)
      list(APPEND defs -DEXPECT_ERR=${ARG_ERR})
    endif()
    add_test(NAME cli_verify_${name} COMMAND ${CMAKE_COMMAND} ${defs} -P ${_vd}/expect_exit.cmake)
    set_tests_properties(cli_verify_${name} PROPERTIES TIMEOUT 60 LABELS cli)
  endfunction()

  kestrel_verify_cli_test(run_dir_clean 0 "verify|${_vd}/run_clean"
    OUT "CLEAN - no contact.*min clearance  \\+1\\.4000 m at t = 1\\.0000 s \\(file clock 1\\.0000 s\\).*obstacle 0 \\(cylinder, line 8\\)")
  kestrel_verify_cli_test(tum_contact 1 "verify|${_vd}/hit.tum|--scene|${_vd}/post.yaml"
    OUT "CONTACT.*note: 21 rows have up to 1 columns after qw.*first contact  t = 0\\.9400 s \\(file clock 100\\.9400 s\\).*obstacle 0 \\(cylinder.*contact intervals \\(1\\).*0\\.9400  *1\\.0600  *0\\.1200.*-0\\.6000")
  kestrel_verify_cli_test(euroc_json 0 "verify|${_vd}/beside.euroc.csv|--scene|${_vd}/post.yaml|--json"
    OUT "\"result\": \"clean\".*\"format\": \"euroc\".*\"min_clearance_m\": 0\\.6[,0]")
  kestrel_verify_cli_test(json_contact 1 "verify|${_vd}/hit.tum|--scene|${_vd}/post.yaml|--json|--format|tum"
    OUT "\"result\": \"contact\".*\"first_contact\": {\"begin\": {\"t_s\": 100\\.940000")
  kestrel_verify_cli_test(bigger_radius_touches 1 "verify|${_vd}/beside.euroc.csv|--scene|${_vd}/post.yaml|--radius|0.75")
  kestrel_verify_cli_test(malformed_row 2 "verify|${_vd}/bad.tum|--scene|${_vd}/post.yaml"
    ERR "bad\\.tum:3: column 4 \\(tz\\): not a number \\(got 'abc'\\)")
  kestrel_verify_cli_test(time_backwards 2 "verify|${_vd}/backwards.tum|--scene|${_vd}/post.yaml"
    ERR "backwards\\.tum:4: time 0\\.05 s does not increase \\(line 2")
  kestrel_verify_cli_test(missing_scene_option 2 "verify|${_vd}/hit.tum" ERR "give the scene with --scene")
  kestrel_verify_cli_test(no_such_file 2 "verify|${_vd}/nothing_here.csv|--scene|${_vd}/post.yaml"
    ERR "no such run folder or trajectory file")
  kestrel_verify_cli_test(bad_format_name 2 "verify|${_vd}/hit.tum|--scene|${_vd}/post.yaml|--format|csv"
    ERR "--format: must be auto, kestrel, tum, euroc or ulog")
  # --plot: the picture is written beside the report (its content: flight_pictures_test).
  add_test(NAME cli_verify_plot
           COMMAND sh -c "rm -f \"$3\"; \"$1\" verify \"$2/hit.tum\" --scene \"$2/post.yaml\" --plot \"$3\" > /dev/null; rc=$?; [ $rc -eq 1 ] && head -c 4 \"$3\" | grep -q PNG && echo 'verify plot: OK'"
                   sh ${CMAKE_BINARY_DIR}/kestrel ${_vd} ${CMAKE_BINARY_DIR}/test_verify_plot.png)
  set_tests_properties(cli_verify_plot PROPERTIES TIMEOUT 60 LABELS cli PASS_REGULAR_EXPRESSION "verify plot: OK")
  kestrel_verify_cli_test(wrong_forced_format 2 "verify|${_vd}/hit.tum|--scene|${_vd}/post.yaml|--format|euroc"
    ERR "hit\\.tum:2: expected at least 8 comma-separated values")

  # Scenes for verification only and the placement checks, on the real UZH-FPV and EuRoC
  # logs against hand-written scenes; the headerless PX4 CSV; no raw bytes in any message.
  set(_vs ${CMAKE_CURRENT_LIST_DIR}/verify_scenes)
  add_test(NAME cli_verify_scenes
           COMMAND sh ${_vs}/verify_scenes.sh ${CMAKE_BINARY_DIR}/kestrel ${KESTREL_DATA_DIR} ${_vs}
                   ${CMAKE_CURRENT_BINARY_DIR}/verify_scenes ${KESTREL_ROOT}/executive/examples/forest.yaml)
  set_tests_properties(cli_verify_scenes PROPERTIES TIMEOUT 120 LABELS cli SKIP_RETURN_CODE 77)
endif()
