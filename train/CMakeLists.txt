# Training: differentiable BiLipNet, data generation, the trainer. The
# labelled-data readers (src/labelled_data.cpp, libmatio) live here until
# src/CMakeLists.txt picks them up.
add_library(diffeocert_train STATIC
  bilipnet_gradient.cpp
  data_generation.cpp
  trainer.cpp
)
target_include_directories(diffeocert_train PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/diffeocert>)
target_link_libraries(diffeocert_train
  PUBLIC diffeocert_core diffeocert_geometry Eigen3::Eigen TBB::tbb
  PRIVATE PkgConfig::MATIO nlohmann_json::nlohmann_json)
