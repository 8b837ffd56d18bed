# The installed CMake package `kestrel` (cmake --install BUILD [--prefix DIR]), for plugin
# modules built outside this tree:
#   find_package(kestrel CONFIG REQUIRED)
#   target_link_libraries(my_plugin PRIVATE kestrel::executive)
# Targets: kestrel::base, kestrel::executive, kestrel::messages (plugins/messages/) and the
# program kestrel::kestrel. Every path in it is relative to the prefix, so the installed
# tree can be moved.
include(CMakePackageConfigHelpers)
set(KESTREL_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/kestrel)
install(EXPORT kestrelTargets NAMESPACE kestrel:: DESTINATION ${KESTREL_INSTALL_CMAKEDIR})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/kestrelConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/kestrelConfig.cmake INSTALL_DESTINATION ${KESTREL_INSTALL_CMAKEDIR})
# 0.x: a minor version may change the plugin API, so only the same major.minor matches.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/kestrelConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/kestrelConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/kestrelConfigVersion.cmake
        DESTINATION ${KESTREL_INSTALL_CMAKEDIR})
