# Maps (BiLipNet, shear), model I/O, normalisation, dynamics: no CGAL, no solvers.
add_library(diffeocert_core STATIC
  accurate_product.cpp
  bilipnet.cpp
  bilipnet_params.cpp
  file_io.cpp
  labelled_data.cpp
  map.cpp
  model_metadata.cpp
  safetensors.cpp
  shear_map.cpp
  planner.cpp
  points_io.cpp
  normalization.cpp
  parse_number.cpp
)
target_include_directories(diffeocert_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/diffeocert>)
target_link_libraries(diffeocert_core
  PUBLIC Eigen3::Eigen TBB::tbb
  PRIVATE nlohmann_json::nlohmann_json OpenSSL::Crypto PkgConfig::MATIO)
