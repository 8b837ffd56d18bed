# Two plugin modules built outside the Kestrel tree, against the installed package (see
# README.md, "Write your own plugin"):
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<kestrel prefix> && cmake --build build
#   cd build && <kestrel prefix>/bin/kestrel run ../ticks.yaml
# tests/package/install_test.sh does exactly this against a freshly installed Kestrel.
cmake_minimum_required(VERSION 3.22)
project(kestrel_plugin_example LANGUAGES CXX)

find_package(kestrel 0.1 CONFIG REQUIRED)

# One plugin per module: each has its own KESTREL_PLUGIN_MODULE entry point.
foreach(plugin tick_source tick_sum)
  add_library(${plugin} MODULE ${plugin}.cpp)
  target_link_libraries(${plugin} PRIVATE kestrel::executive)
  set_target_properties(${plugin} PROPERTIES PREFIX "")  # tick_source.so, as ticks.yaml says
endforeach()
