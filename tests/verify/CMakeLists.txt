diffeocert_add_test(verify_tests
  SOURCES ../core/test_support.cpp coverage_test.cpp boundary_clearance_test.cpp relu_sweep_test.cpp
          shear_certificate_test.cpp train_then_certify_test.cpp local_constants_test.cpp convex_cell_test.cpp
          dynamics_test.cpp
  LIBS diffeocert_train diffeocert_verify diffeocert_geometry diffeocert_core nlohmann_json::nlohmann_json)
target_compile_definitions(verify_tests PRIVATE DIFFEOCERT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
