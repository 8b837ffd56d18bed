# One folder per plugin; each builds an OBJECT library with kestrel_plugin() so its
# registrar is linked into `kestrel`. messages/ is header-only.
add_library(kestrel_messages INTERFACE)
target_include_directories(kestrel_messages INTERFACE $<BUILD_INTERFACE:${KESTREL_ROOT}>)
target_link_libraries(kestrel_messages INTERFACE kestrel_executive Eigen3::Eigen)
# Installed as kestrel::messages, so a plugin module can speak the flight plugins' messages.
kestrel_install_library(kestrel_messages EXPORT_NAME messages
  HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/messages/messages.hpp)

foreach(sub camera collision_monitor dynamics goal logger mavlink mpc perception ros sequence test_plugins)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
