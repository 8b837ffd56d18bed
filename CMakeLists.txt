# 3.22 (what Ubuntu 22.04 ships): nothing newer is used.
cmake_minimum_required(VERSION 3.22)
project(kestrel VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# BUILD_TESTING (ON by default) builds the tests and needs GoogleTest; OFF builds the
# program and the libraries only. CTEST_TARGETS_ADDED keeps CTest's dashboard targets
# (Experimental, Nightly, ...) out of the build.
set_property(GLOBAL PROPERTY CTEST_TARGETS_ADDED 1)
include(CTest)
include(GNUInstallDirs)

option(KESTREL_BENCHMARKS "Build the Google Benchmark suites in bench/" OFF)
option(KESTREL_TSAN_ONLY "Configure only what the concurrency tests need: the executive, models and plugins, no program (the ThreadSanitizer build)" OFF)
set(KESTREL_SANITIZE "" CACHE STRING "Sanitizer: address, undefined, thread or empty")
# libFuzzer targets (tests/fuzz, docs/fuzzing.md): a clang build, with
# KESTREL_SANITIZE=address,undefined; `make fuzz` configures it in build-fuzz/.
option(KESTREL_FUZZ "Build the libFuzzer targets in tests/fuzz (clang only)" OFF)
if(KESTREL_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

if(KESTREL_SANITIZE)
  add_compile_options(-fsanitize=${KESTREL_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${KESTREL_SANITIZE})
endif()

# Warnings are errors on our code only (third-party headers are included as SYSTEM).
# -Wno-restrict: GCC 12 false positive on std::string operator+ (GCC bug 105329).
set(KESTREL_WARNINGS -Wall -Wextra -Werror -Wno-restrict)
if(KESTREL_FUZZ)
  set(KESTREL_WARNINGS -Wall -Wextra)  # clang's warnings differ; g++ builds keep -Werror
endif()

# ---- third-party libraries, all Debian packages (see docs/build.md) ---------------
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
endif()

# The TSan build needs them too: it configures models and plugins (tests/plugins).
find_package(CLI11 QUIET)
find_path(CLI11_INCLUDE_DIR CLI/CLI.hpp REQUIRED)
find_path(NANOFLANN_INCLUDE_DIR nanoflann.hpp REQUIRED)
find_package(fcl REQUIRED)
find_package(SUNDIALS REQUIRED COMPONENTS cvode nvecserial sunmatrixdense sunlinsoldense)
find_package(embree 3 REQUIRED)
find_package(assimp REQUIRED)
find_package(LAPACK REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
# gperftools' tcmalloc (minimal: the allocator, no profiler) for the programs that plan:
# Ipopt 3.11 allocates ~1400 blocks per iteration (its vectors and caches), and glibc's
# malloc / free were ~8 % of a planning step; tcmalloc's per-thread caches make the same
# step ~7 % cheaper, with the same results to the bit (docs/mpc.md, "Allocation").
# Not in sanitizer or fuzz builds (their runtimes bring their own allocator).
if(NOT KESTREL_SANITIZE AND NOT KESTREL_FUZZ)
  pkg_check_modules(TCMALLOC REQUIRED IMPORTED_TARGET libtcmalloc_minimal)
  add_library(kestrel_allocator INTERFACE)
  target_link_libraries(kestrel_allocator INTERFACE PkgConfig::TCMALLOC)
else()
  add_library(kestrel_allocator INTERFACE)
endif()

# OpenCV: only core/imgproc/imgcodecs are installed (150 MB instead of 670 MB for
# libopencv-dev); those packages ship no CMake config, so we import them by hand.
# kestrel_opencv (core, imgproc) is what the program and the plugins link.
# libopencv_imgcodecs loads many more shared libraries (GDAL, GDCM, ...) at every process
# start (figures and their command: docs/build.md), so the program writes its PNGs itself
# (executive/flight/png_writer.cpp, zlib) and only tests and benchmarks that read image
# files link kestrel_opencv_imgcodecs (cv::imread).
find_path(OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
foreach(m core imgproc imgcodecs)
  find_library(OPENCV_${m}_LIBRARY opencv_${m} REQUIRED)
endforeach()
add_library(kestrel_opencv INTERFACE)
target_include_directories(kestrel_opencv SYSTEM INTERFACE ${OPENCV_INCLUDE_DIR})
target_link_libraries(kestrel_opencv INTERFACE ${OPENCV_core_LIBRARY} ${OPENCV_imgproc_LIBRARY})
add_library(kestrel_opencv_imgcodecs INTERFACE)
target_link_libraries(kestrel_opencv_imgcodecs INTERFACE kestrel_opencv ${OPENCV_imgcodecs_LIBRARY})
find_package(ZLIB REQUIRED)

if(KESTREL_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# The repository root is the include root: #include "executive/plugin.hpp".
set(KESTREL_ROOT ${CMAKE_CURRENT_SOURCE_DIR})
set(KESTREL_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH "Real test data (read at run time, never copied)")

# Installed headers keep their paths below include/kestrel/: #include "executive/plugin.hpp".
set(KESTREL_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/kestrel)
include(cmake/kestrel.cmake)

add_subdirectory(executive)
add_subdirectory(models)
add_subdirectory(plugins)
if(NOT KESTREL_TSAN_ONLY)
  add_subdirectory(executive/flight)
  add_subdirectory(executive/cli)
  install(TARGETS kestrel EXPORT kestrelTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  # The MPC's dense KKT solver (plugins/mpc/dense_ma27.hpp) is a shared library, found
  # next to the installed binary wherever the prefix is moved.
  file(RELATIVE_PATH _kestrel_bin_to_lib ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_LIBDIR})
  set_target_properties(kestrel PROPERTIES INSTALL_RPATH "$ORIGIN/${_kestrel_bin_to_lib}")
  install(TARGETS kestrel_dense_ma27 LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  if(KESTREL_BENCHMARKS)
    add_subdirectory(bench)
  endif()
endif()
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()

include(cmake/package.cmake)
