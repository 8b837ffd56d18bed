if(TARGET kestrel_mavlink)
  kestrel_test(mavlink_codec_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/mavlink/codec_test.cpp
               DEPS kestrel_mavlink)
  kestrel_test(mavlink_frames_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/mavlink/frames_test.cpp
               DEPS kestrel_mavlink)
endif()

# The codec against node-mavlink, both ways (tests/plugins/mavlink/crosscheck.mjs).
if(TARGET kestrel_mavlink)
  add_executable(mavlink_codec_tool ${CMAKE_CURRENT_LIST_DIR}/mavlink/codec_tool.cpp)
  target_compile_options(mavlink_codec_tool PRIVATE ${KESTREL_WARNINGS})
  target_link_libraries(mavlink_codec_tool PRIVATE kestrel_mavlink)
  find_program(KESTREL_NODE node)
  if(KESTREL_NODE)
    add_test(NAME mavlink_node_crosscheck
             COMMAND ${KESTREL_NODE} ${CMAKE_CURRENT_LIST_DIR}/mavlink/crosscheck.mjs
                     $<TARGET_FILE:mavlink_codec_tool> ${KESTREL_ROOT}/tests/node
                     ${CMAKE_CURRENT_BINARY_DIR}/mavlink_crosscheck)
    set_tests_properties(mavlink_node_crosscheck PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77)
  endif()
endif()

if(TARGET kestrel_mavlink_plugin)
  kestrel_test(mavlink_link_plugin_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/mavlink/link_plugin_test.cpp
               DEPS kestrel_mavlink_plugin)
endif()
if(TARGET kestrel_mavlink_plugin AND TARGET kestrel_quadrotor)
  kestrel_test(mavlink_attitude_target_test
               SOURCES ${CMAKE_CURRENT_LIST_DIR}/mavlink/attitude_target_test.cpp
               DEPS kestrel_mavlink_plugin kestrel_quadrotor)
endif()
if(TARGET kestrel_mavlink_plugin)
  kestrel_test(mavlink_transport_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/mavlink/transport_test.cpp
               DEPS kestrel_mavlink_plugin)
endif()

# A whole flight through the link in --clock real against the stand-in autopilot
# (tests/plugins/mavlink/vehicle_flight.sh): the flight, the stand-in going silent,
# restarting, flooding the port with garbage, and the attitude output mode. One at a
# time (real-time runs).
get_property(kestrel_linked_plugins GLOBAL PROPERTY KESTREL_PLUGINS)
if(TARGET kestrel AND KESTREL_NODE AND kestrel_linked_plugins MATCHES "kestrel_mavlink_plugin"
   AND kestrel_linked_plugins MATCHES "kestrel_camera_plugin")
  foreach(mode flight silent restart garbage attitude)
    add_test(NAME mavlink_vehicle_${mode}
             COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/mavlink/vehicle_flight.sh $<TARGET_FILE:kestrel>
                     ${KESTREL_ROOT}/tests/node ${KESTREL_ROOT}/executive/examples/vehicle_mavlink.yaml
                     ${CMAKE_BINARY_DIR}/test_vehicle_${mode} ${mode})
    set_tests_properties(mavlink_vehicle_${mode} PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77
                         RESOURCE_LOCK kestrel_real_time_flight
                         PASS_REGULAR_EXPRESSION "vehicle flight \\(${mode}\\): OK")
  endforeach()
endif()

# The N100 schedule's budget, flown through the link's loopback autopilot
# (tests/plugins/mavlink/budget_vehicle.sh; skipped, with its p99s, after 3 tries over budget).
if(TARGET kestrel AND kestrel_linked_plugins MATCHES "kestrel_mavlink_plugin"
   AND kestrel_linked_plugins MATCHES "kestrel_camera_plugin")
  add_test(NAME cli_budget_vehicle_mavlink
           COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/mavlink/budget_vehicle.sh $<TARGET_FILE:kestrel>
                   ${KESTREL_ROOT}/executive/examples/vehicle_mavlink.yaml
                   ${CMAKE_BINARY_DIR}/test_budget_vehicle)
  set_tests_properties(cli_budget_vehicle_mavlink PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77
                       RUN_SERIAL TRUE PASS_REGULAR_EXPRESSION "budget test: OK")
endif()
