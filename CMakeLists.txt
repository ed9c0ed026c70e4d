cmake_minimum_required(VERSION 3.25)
project(couav VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(COUAV_BUILD_TESTS "Build the test suite" ON)
option(COUAV_BUILD_BENCHMARKS "Build the benchmark programs" ON)
option(COUAV_BUILD_FUZZERS "Build the libFuzzer targets (clang; the fuzz preset)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(CouavWarnings)
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=thread")
  # Lets TSan see Fast DDS's timed mutexes (tests/sanitizers/tsan_clocklock.cpp explains).
  target_sources(couav_warnings INTERFACE
    ${CMAKE_CURRENT_SOURCE_DIR}/tests/sanitizers/tsan_clocklock.cpp)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
# Imported torch targets must be visible to libs/rl and to the tests that include losses.hpp.
find_package(Torch REQUIRED)
# Middleware: imported targets used by idl/, libs/transport and services/.
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
# Command lines (services/couav, bench/): CLI11, header-only; its CMake config, else the header.
find_package(CLI11 CONFIG QUIET)
if(NOT TARGET CLI11::CLI11)
  find_path(CLI11_INCLUDE_DIR CLI/CLI.hpp REQUIRED)
  add_library(CLI11::CLI11 INTERFACE IMPORTED)
  target_include_directories(CLI11::CLI11 INTERFACE ${CLI11_INCLUDE_DIR})
endif()

add_subdirectory(idl)
add_subdirectory(libs)
add_subdirectory(services)

if(COUAV_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()

if(COUAV_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

if(COUAV_BUILD_FUZZERS)
  enable_testing()
  add_subdirectory(fuzz)
endif()
