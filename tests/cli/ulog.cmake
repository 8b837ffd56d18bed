# `kestrel ulog` against PX4's reference reader (pyulog's published outputs for the real logs
# in ../shared/data/px4_ulog), against @foxglove/ulog (npm), and `kestrel verify` on a ULog.
if(TARGET kestrel)
  set(_ud ${KESTREL_DATA_DIR}/px4_ulog)
  set(_uc ${CMAKE_CURRENT_LIST_DIR}/ulog)
  function(kestrel_ulog_reference_test name args reference)
    add_test(NAME cli_ulog_${name}
             COMMAND ${CMAKE_COMMAND} -DKESTREL=${CMAKE_BINARY_DIR}/kestrel -DARGS=${args}
                     -DREFERENCE=${reference}
                     -DREFERENCE_OUT=${CMAKE_CURRENT_BINARY_DIR}/ulog_${name}.txt -P ${_uc}/compare_output.cmake)
    set_tests_properties(cli_ulog_${name} PROPERTIES TIMEOUT 60 LABELS cli
                         SKIP_REGULAR_EXPRESSION "not found: skipped")
  endfunction()
  foreach(log sample sample_appended_multiple)
    kestrel_ulog_reference_test(info_${log} "ulog|info|-v|${_ud}/${log}.ulg" ${_ud}/${log}_info.txt)
  endforeach()
  foreach(log sample sample_log_small sample_px4_events)
    kestrel_ulog_reference_test(messages_${log} "ulog|messages|--raw|${_ud}/${log}.ulg"
                                ${_ud}/${log}_messages.txt)
  endforeach()
  # This log embeds no event definitions (pyulog downloads PX4's); the other log's are used.
  kestrel_ulog_reference_test(messages_sample_logging_tagged_and_default_params
    "ulog|messages|--raw|--events|${_ud}/sample_px4_events.ulg|${_ud}/sample_logging_tagged_and_default_params.ulg"
    ${_ud}/sample_logging_tagged_and_default_params_messages.txt)

  # Field values against a second, independent reader (@foxglove/ulog, `make node-deps`).
  find_program(KESTREL_NODE node)
  if(KESTREL_NODE)
    foreach(log sample sample_appended_multiple sample_log_small sample_px4_events
                sample_logging_tagged_and_default_params)
      add_test(NAME cli_ulog_foxglove_${log}
               COMMAND ${KESTREL_NODE} ${KESTREL_ROOT}/tests/node/ulog_crosscheck.mjs
                       ${CMAKE_BINARY_DIR}/kestrel ${_ud}/${log}.ulg
                       "vehicle_local_position:x,y,z,vx,vy,vz"
                       "vehicle_attitude:q[0],q[1],q[2],q[3]")
      set_tests_properties(cli_ulog_foxglove_${log} PROPERTIES TIMEOUT 120 LABELS cli SKIP_RETURN_CODE 77)
    endforeach()
    # Nested types (esc_report[8], position_setpoint) and 64-bit fields.
    add_test(NAME cli_ulog_foxglove_nested
             COMMAND ${KESTREL_NODE} ${KESTREL_ROOT}/tests/node/ulog_crosscheck.mjs
                     ${CMAKE_BINARY_DIR}/kestrel ${_ud}/sample_px4_events.ulg
                     "esc_status:esc[3].esc_rpm,esc[7].esc_current,esc[0].timestamp,esc_count"
                     "position_setpoint_triplet:current.lat,current.lon,next.alt,previous.type"
                     "event:id,arguments[3],log_levels")
    set_tests_properties(cli_ulog_foxglove_nested PROPERTIES TIMEOUT 120 LABELS cli SKIP_RETURN_CODE 77)
  endif()

  if(TARGET kestrel_scene)
    add_test(NAME cli_ulog_verify
             COMMAND sh ${_uc}/verify_ulog.sh ${CMAKE_BINARY_DIR}/kestrel ${_ud} ${_uc}
                     ${CMAKE_CURRENT_BINARY_DIR}/ulog_verify)
    set_tests_properties(cli_ulog_verify PROPERTIES TIMEOUT 120 LABELS cli SKIP_RETURN_CODE 77)
  endif()
endif()
