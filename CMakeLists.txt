cmake_minimum_required(VERSION 3.20)
project(diffeocert VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# The default build is portable (the shipped figures come from it); native
# tuning is an option and must not change a verdict.
option(DIFFEOCERT_NATIVE "Tune for this machine's CPU (-march=native)" OFF)
option(DIFFEOCERT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(DIFFEOCERT_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(DIFFEOCERT_BUILD_PYTHON "Build the Python module (Debian pybind11-dev, python3-dev, python3-numpy)" ON)

# Never -ffast-math: the certificates' rounding-error bounds assume IEEE-754
# round-to-nearest arithmetic. Fused multiply-adds written as std::fma are
# fine, but the compiler must not contract a * b + c on its own: the
# error-free transformations (TwoSum, exact splits) need every operation
# rounded as written, on every CPU.
# (-Wno-missing-field-initializers: options structs are aggregates with
# defaults, initialised by their leading fields.)
add_compile_options(-Wall -Wextra -Wno-missing-field-initializers -fno-fast-math -ffp-contract=off)
# Eigen's AVX-512 kernels trip false maybe-uninitialized warnings in GCC 12.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wno-maybe-uninitialized)
endif()
# Native tuning must not change a result. Two things would: Eigen picks its
# packet width, and with it the order of its sums, from the instruction-set
# macros; and GCC 12's vectorizer forms fused multiply-adds despite
# -ffp-contract=off (vfmaddsub in interval code: the coverage sums moved in
# the last digits). So a native build has no FMA instructions (-mno-fma, and
# -mno-avx512f, whose EVEX forms include them; std::fma stays exact through
# libm) and hides the AVX macros from Eigen,
# which keeps the portable build's SSE packets; the compiler's own loops may
# use the wider vectors (lanes never mix), and the fixed-order products
# choose their widest kernel at run time in every build.
# scripts/check-native.sh builds one and compares its certificates.
set(DIFFEOCERT_NATIVE_FLAGS -march=native -mno-fma -mno-avx512f)
foreach(isa AVX AVX2 FMA F16C AVX512F AVX512DQ AVX512ER AVX512BF16 AVX512VL AVX512BW AVX512CD AVX512PF AVX512FP16)
  list(APPEND DIFFEOCERT_NATIVE_FLAGS -U__${isa}__)
endforeach()
if(DIFFEOCERT_NATIVE)
  add_compile_options(${DIFFEOCERT_NATIVE_FLAGS})
endif()

# --- Trust (issue 9): warnings as errors, sanitizers, fuzzers, revision. ---
option(DIFFEOCERT_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
set(DIFFEOCERT_SANITIZE "" CACHE STRING
    "Sanitizers for every target, e.g. address,undefined (scripts/sanitize.sh)")
option(DIFFEOCERT_FUZZ "Build the libFuzzer targets of fuzz/ (needs clang)" OFF)
if(DIFFEOCERT_WERROR)
  add_compile_options(-Werror)
endif()
if(DIFFEOCERT_SANITIZE)
  add_compile_options(-fsanitize=${DIFFEOCERT_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${DIFFEOCERT_SANITIZE})
endif()
if(DIFFEOCERT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "DIFFEOCERT_FUZZ needs clang (CXX=clang++-14)")
  endif()
  # Coverage feedback for the libraries; fuzz/ links the libFuzzer driver.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
# The source revision certificates record: `git describe` at build time
# (cmake/Revision.cmake writes generated/diffeocert/revision.h; see there).
find_package(Git QUIET)
add_custom_target(diffeocert_revision
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DGIT=${GIT_EXECUTABLE}
          -DOUT=${CMAKE_BINARY_DIR}/generated/diffeocert/revision.h -P ${CMAKE_SOURCE_DIR}/cmake/Revision.cmake
  BYPRODUCTS ${CMAKE_BINARY_DIR}/generated/diffeocert/revision.h VERBATIM)
# --- end trust ---

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.2 REQUIRED)
find_package(CLI11 QUIET)
find_package(TBB REQUIRED)
find_package(CGAL REQUIRED)
find_package(NLopt REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
pkg_check_modules(NETTLE REQUIRED IMPORTED_TARGET nettle)  # SHA-256 of inputs in certificates (src/sha256.cpp)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)     # checking compressed .mat variables before libmatio reads them (src/mat_v5_index.cpp)
find_package(yaml-cpp REQUIRED)  # property files; ROS map_server occupancy maps (geometry/occupancy_map.cpp)
find_package(PNG REQUIRED)       # occupancy maps' PNG images
include(GNUInstallDirs)
# The Python module links the static libraries into a shared object; one
# setting for every build so results and timings do not depend on it.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

set(DIFFEOCERT_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH
    "Reference material (test vectors, docs) shared beside the repository")
include(cmake/RuntimeLibraries.cmake)
configure_file(src/version.h.in ${CMAKE_BINARY_DIR}/generated/diffeocert/version.h @ONLY)

# Headers are included as <diffeocert/src/bilipnet.h>, inside the project as
# by its users: the build tree's include/diffeocert links to the repository,
# and the install tree has include/diffeocert/<folder>/*.h.
set(DIFFEOCERT_INCLUDE_ROOT ${CMAKE_BINARY_DIR}/include)
file(MAKE_DIRECTORY ${DIFFEOCERT_INCLUDE_ROOT})
file(CREATE_LINK ${PROJECT_SOURCE_DIR} ${DIFFEOCERT_INCLUDE_ROOT}/diffeocert SYMBOLIC)
add_subdirectory(src)
add_subdirectory(geometry)
add_subdirectory(planner)
add_subdirectory(verify)
add_subdirectory(train)
add_subdirectory(reports)
add_subdirectory(api)
add_subdirectory(cli)
add_subdirectory(tools)

if(DIFFEOCERT_BUILD_PYTHON)
  # Pin Debian's interpreter (its numpy and its dist-packages): a pyenv or venv
  # python first on PATH would build a module the system python cannot import.
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the module and its tests")
  endif()
  find_package(Python 3.7 COMPONENTS Interpreter Development.Module)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 2.6 CONFIG QUIET)
  if(Python_FOUND AND pybind11_FOUND)
    add_subdirectory(python)
  else()
    message(WARNING "diffeocert: no Python module (needs Debian packages pybind11-dev and python3-dev; "
                    "-DDIFFEOCERT_BUILD_PYTHON=OFF silences this)")
  endif()
endif()

if(DIFFEOCERT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(DIFFEOCERT_FUZZ)
  add_subdirectory(fuzz)
endif()
if(DIFFEOCERT_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()

# ---------------------------------------------------------------- install
# `cmake --install build [--prefix P]`: the binary, the libraries with their
# headers (include/diffeocert/<folder>/*.h, included as <diffeocert/src/bilipnet.h>),
# CMake package files so `find_package(diffeocert)` works, and the Python module.
include(CMakePackageConfigHelpers)
set(DIFFEOCERT_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/diffeocert CACHE STRING
    "Where diffeocertConfig.cmake is installed, relative to the prefix")
set(diffeocert_libraries diffeocert_core diffeocert_geometry diffeocert_planner diffeocert_verify diffeocert_train diffeocert_reports
    diffeocert_api)
foreach(lib ${diffeocert_libraries})
  string(REPLACE "diffeocert_" "" short ${lib})
  set_target_properties(${lib} PROPERTIES EXPORT_NAME ${short})
endforeach()
# Code that shares Eigen objects with the libraries must be built for the same
# instruction set (Eigen's alignment follows it): a native build passes its
# flag on to the packages' users.
if(DIFFEOCERT_NATIVE)
  target_compile_options(diffeocert_core INTERFACE ${DIFFEOCERT_NATIVE_FLAGS})
endif()
# diffeocert::diffeocert: every library.
add_library(diffeocert_all INTERFACE)
set_target_properties(diffeocert_all PROPERTIES EXPORT_NAME diffeocert)
target_link_libraries(diffeocert_all INTERFACE ${diffeocert_libraries})
install(TARGETS diffeocert RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS ${diffeocert_libraries} diffeocert_all EXPORT diffeocertTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
foreach(dir src geometry planner verify train reports api)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/diffeocert/${dir}
          FILES_MATCHING PATTERN "*.h" PATTERN "*_internal.h" EXCLUDE)
endforeach()
install(FILES ${CMAKE_BINARY_DIR}/generated/diffeocert/version.h ${CMAKE_BINARY_DIR}/generated/diffeocert/revision.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/diffeocert)
install(EXPORT diffeocertTargets NAMESPACE diffeocert:: DESTINATION ${DIFFEOCERT_INSTALL_CMAKEDIR})
configure_package_config_file(cmake/diffeocertConfig.cmake.in ${CMAKE_BINARY_DIR}/diffeocertConfig.cmake
                              INSTALL_DESTINATION ${DIFFEOCERT_INSTALL_CMAKEDIR})
write_basic_package_version_file(${CMAKE_BINARY_DIR}/diffeocertConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/diffeocertConfig.cmake ${CMAKE_BINARY_DIR}/diffeocertConfigVersion.cmake
        DESTINATION ${DIFFEOCERT_INSTALL_CMAKEDIR})
