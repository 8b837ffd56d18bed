# `kestrel run` and its settings (need every flight plugin in the program): the wiring is
# checked at start (an unwired required input is exit 2 naming task.port and the file).
get_property(kestrel_linked_plugins GLOBAL PROPERTY KESTREL_PLUGINS)
set(KESTREL_FLIGHT_PLUGINS_BUILT TRUE)
foreach(p camera perception mpc dynamics collision_monitor logger)
  if(NOT kestrel_linked_plugins MATCHES "${p}")
    set(KESTREL_FLIGHT_PLUGINS_BUILT FALSE)
  endif()
endforeach()
if(TARGET kestrel AND KESTREL_FLIGHT_PLUGINS_BUILT)
  add_test(NAME cli_run_unwired_input COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/unwired_input.sh
           $<TARGET_FILE:kestrel> ${KESTREL_ROOT}/executive/examples/forest.yaml
           ${CMAKE_CURRENT_BINARY_DIR}/unwired_input)
  set_tests_properties(cli_run_unwired_input PROPERTIES TIMEOUT 300 PASS_REGULAR_EXPRESSION "unwired input: OK")
endif()
# The camera's intrinsics reach perception through the frames (`--set camera.fx_px=400`).
if(TARGET kestrel AND KESTREL_FLIGHT_PLUGINS_BUILT)
  add_test(NAME cli_run_frame_camera COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/frame_camera.sh
           $<TARGET_FILE:kestrel> ${KESTREL_ROOT}/executive/examples/forest.yaml
           ${CMAKE_CURRENT_BINARY_DIR}/frame_camera)
  set_tests_properties(cli_run_frame_camera PROPERTIES TIMEOUT 300 PASS_REGULAR_EXPRESSION "frame camera: OK")
endif()
