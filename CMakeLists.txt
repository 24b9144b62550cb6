# FlexLab: one build for the model, the controllers, the rigs and loops, the server and the tests.
cmake_minimum_required(VERSION 3.22)
project(FlexLab VERSION 0.3.0 LANGUAGES C CXX)  # /api/version, flexlab help, the .deb

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FLEXLAB_BUILD_TESTS "Build the unit and integration tests" ON)
option(FLEXLAB_BUILD_BENCHMARKS "Build the benchmarks (Google Benchmark)" ON)
# Test executables as unity builds: each batch of test files is one compile, so Eigen's
# decompositions are instantiated once per batch instead of once per file (the test build
# takes about half the time; docs/performance.md "First start"). Turn it off to rebuild a
# single test file on its own while working on it.
option(FLEXLAB_UNITY_TESTS "Compile the test executables as unity builds" ON)
set(FLEXLAB_UNITY_BATCH 16 CACHE STRING "Test files per unity compile")

add_compile_options(-Wall -Wextra -Wpedantic)
# GCC 12 reports a false -Wrestrict inside std::string concatenation (GCC bug 105329).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-restrict)
endif()

# Dependencies: all from Debian packages (scripts/setup installs them).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(SUNDIALS 6 REQUIRED COMPONENTS cvode nvecserial sunmatrixdense sunlinsoldense)
find_package(LAPACK REQUIRED)
find_package(Boost 1.74 REQUIRED)   # Beast and Asio, header-only
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)  # the rig protocol's HMAC-SHA-256, randomness
find_library(SLICOT_LIBRARY NAMES slicot REQUIRED)
add_library(slicot::slicot UNKNOWN IMPORTED)
set_target_properties(slicot::slicot PROPERTIES IMPORTED_LOCATION ${SLICOT_LIBRARY}
  INTERFACE_LINK_LIBRARIES "${LAPACK_LIBRARIES}")

set(FLEXLAB_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
add_subdirectory(model)
add_subdirectory(control)
add_subdirectory(hardware)
add_subdirectory(server)
include(cmake/install.cmake)

if(FLEXLAB_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
