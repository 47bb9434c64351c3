# The CI kit (ci-gate.sh, the GitHub / GitLab workflows, the Dockerfile) and the
# documentation's quick starts and links (README.md, docs/), run with the system python (Python_EXECUTABLE).
if(NOT Python_EXECUTABLE)
  find_package(Python 3.7 COMPONENTS Interpreter)
endif()
if(NOT Python_EXECUTABLE)
  message(WARNING "diffeocert: no python3, no CI-kit tests")
  return()
endif()
foreach(t ci_gate ci_workflows dockerfile readme)
  add_test(NAME ${t}
           COMMAND ${Python_EXECUTABLE} -m unittest -v test_${t}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(${t} PROPERTIES TIMEOUT 900
    ENVIRONMENT "DIFFEOCERT_SOURCE_DIR=${PROJECT_SOURCE_DIR};DIFFEOCERT_BINARY=$<TARGET_FILE:diffeocert>;DIFFEOCERT_BUILD_DIR=${CMAKE_BINARY_DIR};DIFFEOCERT_SHARED_DIR=${DIFFEOCERT_SHARED_DIR};PYTHONPATH=${CMAKE_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1")
endforeach()

# The map suite's reduced form (scripts/map-suite.py --quick): the own-map recipe end to end on one
# small map at 40 epochs (train, certify --max-speed 1, evaluate), and a check of the table it writes:
# a certified verdict and finite numbers in every column.
add_test(NAME map_suite_quick
         COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/map-suite.py --quick
                 --binary $<TARGET_FILE:diffeocert> --out ${CMAKE_BINARY_DIR}/map-suite-quick)
set_tests_properties(map_suite_quick PROPERTIES TIMEOUT 600 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")

# The README's "Maps with holes" table (scripts/sphere-world-table.py) in its reduced form: both room
# models certified with their property file and planned over a 4 x 4 grid (51 samples); the script
# fails on a verdict other than certified or a number that is not finite (about 2 s).
add_test(NAME sphere_world_table_quick
         COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/sphere-world-table.py --quick
                 --binary $<TARGET_FILE:diffeocert> --work ${CMAKE_BINARY_DIR}/sphere-world-table-quick)
set_tests_properties(sphere_world_table_quick PROPERTIES TIMEOUT 120 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")

# The Python module's own tests (python/tests), importing the module from the build tree.
if(TARGET _diffeocert)
  add_test(NAME python_module
           COMMAND ${Python_EXECUTABLE} -m unittest discover -s ${PROJECT_SOURCE_DIR}/python/tests -p "test_*.py" -v)
  set_tests_properties(python_module PROPERTIES TIMEOUT 900
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;DIFFEOCERT_SHARED_DIR=${DIFFEOCERT_SHARED_DIR};DIFFEOCERT_SOURCE_DIR=${PROJECT_SOURCE_DIR};DIFFEOCERT_BINARY=$<TARGET_FILE:diffeocert>;PYTHONDONTWRITEBYTECODE=1")
endif()

# --reproducible certificates and plans of examples/ and the test models,
# byte for byte against tests/golden/reproducible.sha256 (scripts/check-reproducible.sh;
# --update rewrites the manifest when a change of output is intended).
add_test(NAME reproducible
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check-reproducible.sh $<TARGET_FILE:diffeocert>)
set_tests_properties(reproducible PROPERTIES TIMEOUT 300 LABELS reproducible
  ENVIRONMENT "DIFFEOCERT_SHARED_DIR=${DIFFEOCERT_SHARED_DIR}")
