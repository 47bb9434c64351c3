# End-to-end: the built binary's exit codes, messages and outputs.
diffeocert_add_test(cli_tests
  SOURCES cli_test.cpp bad_inputs_test.cpp determinism_test.cpp
  LIBS diffeocert_core nlohmann_json::nlohmann_json)
target_compile_definitions(cli_tests PRIVATE DIFFEOCERT_BINARY="$<TARGET_FILE:diffeocert>")
add_dependencies(cli_tests diffeocert)
