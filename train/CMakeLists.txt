# Training: differentiable BiLipNet, data generation, configuration, loss,
# optimiser, the loop, logs and checkpoints, planner measures, sweeps. No
# libmatio here: the labelled-data readers (src/) open it on first use, and its
# pkg-config -L (HDF5's private directory) would give every binary a RUNPATH.
add_library(diffeocert_train STATIC
  adam.cpp
  bilipnet_gradient.cpp
  checkpoint.cpp
  config.cpp
  coverage_probe.cpp
  own_map.cpp
  data_generation.cpp
  loss.cpp
  path_quality.cpp
  planner_report.cpp
  sphere_world_training.cpp
  sweep.cpp
  trainer.cpp
  training_log.cpp
)
target_include_directories(diffeocert_train PUBLIC
  $<BUILD_INTERFACE:${DIFFEOCERT_INCLUDE_ROOT}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(diffeocert_train
  PUBLIC diffeocert_core diffeocert_geometry diffeocert_verify Eigen3::Eigen TBB::tbb
  PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(diffeocert_train diffeocert_revision)  # trainer.cpp records the revision in the model
