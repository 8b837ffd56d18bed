# One folder per plugin; each builds an OBJECT library with kestrel_plugin() so its
# registrar is linked into `kestrel`. messages/ is header-only.
add_library(kestrel_messages INTERFACE)
target_include_directories(kestrel_messages INTERFACE ${KESTREL_ROOT})
target_link_libraries(kestrel_messages INTERFACE kestrel_executive Eigen3::Eigen)

foreach(sub camera collision_monitor dynamics goal logger mpc perception ros test_plugins)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
