# `cmake --install` and a consumer project against the installed package.
if(NOT DEFINED DIFFEOCERT_PYTHON_INSTALL_DIR)
  set(DIFFEOCERT_PYTHON_INSTALL_DIR "none")
endif()
set(python_for_test "${Python_EXECUTABLE}")
if(NOT python_for_test)
  set(python_for_test python3)
endif()
add_test(NAME install_consumer
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR}
                 ${DIFFEOCERT_SHARED_DIR} ${python_for_test} ${DIFFEOCERT_PYTHON_INSTALL_DIR})
set_tests_properties(install_consumer PROPERTIES TIMEOUT 1200)
