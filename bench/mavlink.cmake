if(TARGET kestrel_mavlink)
  kestrel_bench(bench_mavlink SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_mavlink.cpp DEPS kestrel_mavlink)
endif()
