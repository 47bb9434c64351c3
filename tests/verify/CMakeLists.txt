diffeocert_add_test(verify_tests
  SOURCES ../core/test_support.cpp coverage_test.cpp boundary_clearance_test.cpp relu_sweep_test.cpp shear_certificate_test.cpp train_then_certify_test.cpp weight_error_test.cpp degenerate_requests_test.cpp
  LIBS diffeocert_train diffeocert_verify diffeocert_geometry diffeocert_core nlohmann_json::nlohmann_json)
