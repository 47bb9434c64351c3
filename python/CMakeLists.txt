# The Python module `diffeocert`: a pybind11 extension (_diffeocert) over the
# same libraries as the CLI, plus pure-Python parts (Flax export). The build
# tree's python/ folder is importable as is (PYTHONPATH=build/python).
pybind11_add_module(_diffeocert MODULE NO_EXTRAS module.cpp)
target_link_libraries(_diffeocert PRIVATE diffeocert_api diffeocert_train diffeocert_reports)
target_include_directories(_diffeocert PRIVATE ${PROJECT_SOURCE_DIR})
set(package_dir ${CMAKE_BINARY_DIR}/python/diffeocert)
set_target_properties(_diffeocert PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${package_dir})
set(python_sources diffeocert/__init__.py diffeocert/flax_export.py)
foreach(f ${python_sources})
  configure_file(${f} ${CMAKE_BINARY_DIR}/python/${f} COPYONLY)
endforeach()

# Debian's python3 finds /usr/lib/python3.X/dist-packages and /usr/local/lib/python3.X/dist-packages.
set(DIFFEOCERT_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where the Python package is installed, relative to the prefix")
install(TARGETS _diffeocert LIBRARY DESTINATION ${DIFFEOCERT_PYTHON_INSTALL_DIR}/diffeocert)
install(FILES ${python_sources} DESTINATION ${DIFFEOCERT_PYTHON_INSTALL_DIR}/diffeocert)
# Its tests are registered in tests/ci/CMakeLists.txt (after enable_testing).
