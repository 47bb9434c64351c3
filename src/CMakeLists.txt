# Maps (BiLipNet, shear), model I/O, normalisation, dynamics: no CGAL, no solvers.
add_library(diffeocert_core STATIC
  accurate_product.cpp
  bilipnet.cpp
  bilipnet_params.cpp
  eigen_blocking.cpp
  file_io.cpp
  fixed_order_product.cpp
  fixed_order_product_baseline.cpp
  labelled_data.cpp
  mat_v5_index.cpp
  map.cpp
  model_metadata.cpp
  safetensors.cpp
  sha256.cpp
  shear_map.cpp
  sphere_world.cpp
  points_io.cpp
  normalization.cpp
  directed_decimal.cpp
  parse_number.cpp
  runtime_library.cpp
  process_setup.cpp
)
# The fixed-order product's wider kernels (src/fixed_order_product.h): one
# translation unit per instruction set, chosen at run time, so the portable
# build uses them and every CPU gets the same bits.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  target_sources(diffeocert_core PRIVATE fixed_order_product_avx2.cpp fixed_order_product_avx512.cpp)
  set_source_files_properties(fixed_order_product_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2")
  set_source_files_properties(fixed_order_product_avx512.cpp PROPERTIES COMPILE_OPTIONS "-mavx512f")
  set_source_files_properties(fixed_order_product.cpp PROPERTIES COMPILE_DEFINITIONS DIFFEOCERT_X86_PRODUCT_KERNELS=1)
endif()
target_include_directories(diffeocert_core PUBLIC
  $<BUILD_INTERFACE:${DIFFEOCERT_INCLUDE_ROOT}> $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(diffeocert_core
  PUBLIC Eigen3::Eigen TBB::tbb
  PRIVATE nlohmann_json::nlohmann_json PkgConfig::NETTLE ZLIB::ZLIB ${CMAKE_DL_LIBS})
# libmatio: headers only, opened on first use (cmake/RuntimeLibraries.cmake).
target_include_directories(diffeocert_core PRIVATE ${MATIO_INCLUDE_DIRS})
