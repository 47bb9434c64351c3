# libFuzzer targets, one per parser (DIFFEOCERT_FUZZ=ON, clang). Seed corpora
# in fuzz/corpus/<target>/; scripts/fuzz.sh runs each for a bounded time.
function(diffeocert_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated)
  target_link_libraries(${name} PRIVATE ${ARG_LIBS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

diffeocert_add_fuzzer(safetensors_fuzzer SOURCES safetensors_fuzzer.cpp LIBS diffeocert_core)
diffeocert_add_fuzzer(wkt_fuzzer SOURCES wkt_fuzzer.cpp LIBS diffeocert_geometry)
diffeocert_add_fuzzer(geojson_fuzzer SOURCES geojson_fuzzer.cpp LIBS diffeocert_geometry)
diffeocert_add_fuzzer(points_fuzzer SOURCES points_fuzzer.cpp LIBS diffeocert_core)
diffeocert_add_fuzzer(labelled_csv_fuzzer SOURCES labelled_csv_fuzzer.cpp LIBS diffeocert_core)
diffeocert_add_fuzzer(labelled_mat_fuzzer SOURCES labelled_mat_fuzzer.cpp LIBS diffeocert_core)
diffeocert_add_fuzzer(certificate_fuzzer SOURCES certificate_fuzzer.cpp LIBS diffeocert_reports nlohmann_json::nlohmann_json)
diffeocert_add_fuzzer(train_config_fuzzer SOURCES train_config_fuzzer.cpp LIBS diffeocert_train)
diffeocert_add_fuzzer(partial_certificate_fuzzer SOURCES partial_certificate_fuzzer.cpp LIBS diffeocert_reports nlohmann_json::nlohmann_json)
add_custom_target(fuzzers DEPENDS safetensors_fuzzer wkt_fuzzer geojson_fuzzer points_fuzzer labelled_csv_fuzzer
                                  labelled_mat_fuzzer certificate_fuzzer train_config_fuzzer partial_certificate_fuzzer)
