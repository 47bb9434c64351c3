cmake_minimum_required(VERSION 3.20)
project(diffeocert VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DIFFEOCERT_NATIVE "Tune for this machine's CPU (-march=native)" ON)
option(DIFFEOCERT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(DIFFEOCERT_BUILD_BENCH "Build the Google Benchmark programs" ON)

# Never -ffast-math: the certificates' rounding-error bounds assume IEEE-754
# round-to-nearest arithmetic (fused multiply-add is fine: one rounding).
add_compile_options(-Wall -Wextra -fno-fast-math)
# Eigen's AVX-512 kernels trip false maybe-uninitialized warnings in GCC 12.
add_compile_options(-Wno-maybe-uninitialized)
if(DIFFEOCERT_NATIVE)
  add_compile_options(-march=native)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.2 REQUIRED)
find_package(CLI11 QUIET)
find_package(TBB REQUIRED)
find_package(CGAL REQUIRED)
find_package(NLopt REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
find_package(Threads REQUIRED)
find_package(OpenSSL REQUIRED)  # SHA-256 of inputs in certificates
find_package(yaml-cpp REQUIRED)  # ROS map_server occupancy maps (geometry/occupancy_map.cpp)
find_package(PNG REQUIRED)       # their PNG images

set(DIFFEOCERT_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH
    "Reference material (test vectors, docs) shared beside the repository")
include(cmake/RuntimeLibraries.cmake)
configure_file(src/version.h.in ${CMAKE_BINARY_DIR}/generated/diffeocert/version.h @ONLY)

# Include root is the repository: #include "src/bilipnet.h", "geometry/safe_set.h".
add_subdirectory(src)
add_subdirectory(geometry)
add_subdirectory(verify)
add_subdirectory(train)
add_subdirectory(reports)
add_subdirectory(cli)
add_subdirectory(tools)

if(DIFFEOCERT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(DIFFEOCERT_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()
