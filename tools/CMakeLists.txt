# Generators of large inputs (benchmarks, scale tests); not part of the product.
add_library(diffeocert_scale_inputs STATIC scale_inputs.cpp)
target_include_directories(diffeocert_scale_inputs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(diffeocert_scale_inputs PUBLIC diffeocert_geometry diffeocert_core PRIVATE PNG::PNG)

add_executable(diffeocert-make-input make_scale_input.cpp)
target_link_libraries(diffeocert-make-input PRIVATE diffeocert_scale_inputs)
if(TARGET CLI11::CLI11)
  target_link_libraries(diffeocert-make-input PRIVATE CLI11::CLI11)
endif()
