# The executive: time, clocks, channels, plugin API + loader, scheduler, schedule parser.
# Depends on nothing of ours.
kestrel_library(kestrel_executive
  SOURCES params.cpp plugin.cpp diagnostics.cpp timing.cpp scheduler.cpp schedule.cpp runner.cpp
  DEPS yaml-cpp Eigen3::Eigen Threads::Threads ${CMAKE_DL_LIBS})
target_compile_definitions(kestrel_executive PRIVATE KESTREL_VERSION="${PROJECT_VERSION}")
