# The high-level calls the CLI and the Python module share: `certify` as one
# call (property file, flags, gates, figures' data) and property files (YAML);
# `plan`, `evaluate`, `report` and `train` as jobs (Resolve, Run, Finish), the merge
# of partial plans; the world-to-model normalisation every command resolves
# the same way.
add_library(diffeocert_api STATIC
  certify_job.cpp
  evaluate_job.cpp
  model_normalization.cpp
  output_paths.cpp
  plan_job.cpp
  plan_merge.cpp
  property_file.cpp
  report_job.cpp
  train_job.cpp
)
target_include_directories(diffeocert_api PUBLIC
  $<BUILD_INTERFACE:${DIFFEOCERT_INCLUDE_ROOT}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(diffeocert_api
  PUBLIC diffeocert_train diffeocert_reports diffeocert_verify diffeocert_planner diffeocert_geometry diffeocert_core nlohmann_json::nlohmann_json
  PRIVATE yaml-cpp TBB::tbb)
