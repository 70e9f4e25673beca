cmake_minimum_required(VERSION 3.20)
project(sinscal VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SINSCAL_BUILD_TESTS "Build the unit tests" ON)
option(SINSCAL_BUILD_BENCH "Build the benchmarks (needs Google Benchmark)" ON)
option(SINSCAL_WERROR "Treat warnings as errors" OFF)
option(SINSCAL_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(SINSCAL_FUZZ "Build the libFuzzer targets of fuzz/ (needs clang++)" OFF)
option(SINSCAL_BUILD_PYTHON "Build the Python module (needs python3-dev, python3-numpy, pybind11-dev)" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.71 REQUIRED)            # Odeint is header-only
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 2.1 REQUIRED)
find_package(FastFloat 3.9 REQUIRED)       # io/: CSV numbers (Debian libfast-float-dev)

# Common warning/options interface target, linked by every sinscal target.
add_library(sinscal_options INTERFACE)
target_compile_options(sinscal_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
  -Wno-sign-conversion)
if(SINSCAL_WERROR)
  target_compile_options(sinscal_options INTERFACE -Werror)
endif()
if(SINSCAL_SANITIZE)
  target_compile_options(sinscal_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
    -fno-sanitize-recover=undefined)
  target_link_options(sinscal_options INTERFACE -fsanitize=address,undefined)
endif()

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(SinscalLibrary)

# Dependencies run one way: mechanization -> simulator, mechanization -> filter -> observability;
# io (files, JSON, units) sits on top of the math libraries; runs (the commands as library calls) on
# top of io; cli and the Python module on top of runs.
add_subdirectory(mechanization)
add_subdirectory(simulator)
add_subdirectory(filter)
add_subdirectory(observability)
add_subdirectory(noise)
add_subdirectory(design)
add_subdirectory(campaign)
add_subdirectory(io)
add_subdirectory(interop)
add_subdirectory(runs)
add_subdirectory(report)
add_subdirectory(cli)
include(SinscalInstall)     # install rules, CMake package (cmake/SinscalInstall.cmake)
if(SINSCAL_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(SINSCAL_BUILD_TESTS)
  enable_testing()
  find_package(Catch2 2 REQUIRED)
  add_subdirectory(tests)
endif()

if(SINSCAL_FUZZ)
  add_subdirectory(fuzz)
endif()

if(SINSCAL_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  else()
    message(STATUS "Google Benchmark not found: bench/ targets are skipped")
  endif()
endif()

include(SinscalPackage)      # cpack -G DEB (cmake/SinscalPackage.cmake)
