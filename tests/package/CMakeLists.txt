# The installed package: `cmake --install` into a scratch prefix (removed after), the
# out-of-tree example in plugin_module/ built against it with find_package(kestrel), and its
# modules flown by the installed `kestrel` (modules:). Configures and builds the tiny
# example only.
add_test(NAME package_install_plugin_module
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR}
          ${CMAKE_CURRENT_SOURCE_DIR}/plugin_module
          ${CMAKE_CURRENT_BINARY_DIR}/package_test.tmp
          ${CMAKE_CXX_COMPILER} "${CMAKE_CXX_COMPILER_LAUNCHER}")
set_tests_properties(package_install_plugin_module PROPERTIES TIMEOUT 300)
