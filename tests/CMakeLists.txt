# GoogleTest suites under CTest, one folder per library. Tests read the
# reference material from DIFFEOCERT_SHARED_DIR (../shared by default).
include(GoogleTest)

function(diffeocert_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} diffeocert_test_support GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated)
  # Labelled with the executable's name: `ctest -L core_tests` (scripts/sanitize.sh picks suites).
  # TIMEOUT: a hung case (a child process that never returns) fails after 15
  # minutes instead of holding CI until its limit (the slowest case takes ~20 s,
  # a few minutes under the sanitizers).
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES ENVIRONMENT "DIFFEOCERT_SHARED_DIR=${DIFFEOCERT_SHARED_DIR}" LABELS ${name} TIMEOUT 900)
endfunction()

add_subdirectory(support)
foreach(dir core geometry planner verify train reports api cli ci install)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
