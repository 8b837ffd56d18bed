kestrel_bench(bench_perception
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_perception.cpp
  DEPS kestrel_perception kestrel_opencv_imgcodecs)
