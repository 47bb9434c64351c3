diffeocert_add_test(core_tests
  SOURCES directed_decimal_test.cpp fuzz_inputs_test.cpp mat_file_test.cpp bilipnet_test.cpp safetensors_test.cpp shear_map_test.cpp inverse_test.cpp points_io_test.cpp file_io_test.cpp process_setup_test.cpp sha256_test.cpp norm_bound_test.cpp fixed_order_product_test.cpp sphere_world_test.cpp
  LIBS diffeocert_core nlohmann_json::nlohmann_json ZLIB::ZLIB TBB::tbb)
