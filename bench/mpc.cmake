if(TARGET kestrel_mpc AND TARGET kestrel_obstacle_map)
  kestrel_bench(bench_mpc
    SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_mpc.cpp ${CMAKE_CURRENT_LIST_DIR}/multiple_shooting_nlp.cpp
    DEPS kestrel_mpc kestrel_obstacle_map)
endif()
