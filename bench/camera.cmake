kestrel_bench(bench_camera
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_camera.cpp
  DEPS kestrel_camera_plugin kestrel_scene kestrel_messages)
