# One whole lockstep flight (the default schedule, every flight plugin): simulated seconds
# per wall second, and each task's share (docs/flight.md, "Simulation speed").
get_property(kestrel_bench_plugins GLOBAL PROPERTY KESTREL_PLUGINS)
if(TARGET kestrel_scene AND kestrel_bench_plugins MATCHES "mpc" AND kestrel_bench_plugins MATCHES "camera")
  kestrel_bench(bench_flight SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_flight.cpp
                DEPS kestrel_executive kestrel_scene ${kestrel_bench_plugins})
endif()
