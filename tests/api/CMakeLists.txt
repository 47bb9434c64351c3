# Property files, `certify`, `plan`, `evaluate`, `report` and `train` as jobs (api/), on real models.
diffeocert_add_test(api_tests
  SOURCES property_file_test.cpp certify_job_test.cpp plan_job_test.cpp sphere_world_coverage_test.cpp
    evaluate_job_test.cpp report_job_test.cpp options_validity_test.cpp train_job_test.cpp
  LIBS diffeocert_api diffeocert_reports diffeocert_verify diffeocert_geometry diffeocert_core nlohmann_json::nlohmann_json)
target_compile_definitions(api_tests PRIVATE DIFFEOCERT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
