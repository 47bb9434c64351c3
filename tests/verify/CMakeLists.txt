diffeocert_add_test(verify_tests
  SOURCES coverage_test.cpp boundary_clearance_test.cpp relu_sweep_test.cpp
          shear_certificate_test.cpp train_then_certify_test.cpp local_constants_test.cpp convex_cell_test.cpp
          dynamics_test.cpp engines_test.cpp weight_error_test.cpp degenerate_requests_test.cpp
          shard_merge_test.cpp sweep_cutoff_test.cpp area_bounds_test.cpp engine_registry_test.cpp
  LIBS diffeocert_train diffeocert_scale_inputs diffeocert_verify diffeocert_geometry diffeocert_core nlohmann_json::nlohmann_json)
target_compile_definitions(verify_tests PRIVATE DIFFEOCERT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
diffeocert_add_test(soundness_campaign_tests
  SOURCES soundness_campaign_test.cpp
  LIBS diffeocert_campaign diffeocert_verify diffeocert_geometry diffeocert_core)
diffeocert_add_test(sphere_world_certificate_tests
  SOURCES sphere_world_certificate_test.cpp
  LIBS diffeocert_campaign diffeocert_verify diffeocert_geometry diffeocert_core)
# The region enumeration's parts (verify/region_enumeration*.cpp, issue 25).
diffeocert_add_test(region_enumeration_tests
  SOURCES region_enumeration_test.cpp region_finisher_test.cpp linear_regions_test.cpp jacobian_product_bounds_test.cpp
          flip_sets_test.cpp region_image_test.cpp region_sampling_test.cpp region_tiling_test.cpp
  LIBS diffeocert_verify diffeocert_geometry diffeocert_core)
