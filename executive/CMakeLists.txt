# The executive core: clocks, channels, plugin API + loader, scheduler, schedule parser.
# Depends on the base layer (executive/base/) only.
add_subdirectory(base)
kestrel_library(kestrel_executive
  SOURCES plugin.cpp diagnostics.cpp timing.cpp scheduler.cpp schedule.cpp runner.cpp fault.cpp
  DEPS kestrel_base yaml-cpp Eigen3::Eigen Threads::Threads ${CMAKE_DL_LIBS})
target_compile_definitions(kestrel_executive PRIVATE KESTREL_VERSION="${PROJECT_VERSION}")

# Installed as kestrel::executive: everything a plugin module needs (the plugin API, ports,
# channels and the test feed of testing.hpp), with the core headers of this folder only.
file(GLOB KESTREL_EXECUTIVE_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.hpp)
kestrel_install_library(kestrel_executive EXPORT_NAME executive HEADERS ${KESTREL_EXECUTIVE_HEADERS})
