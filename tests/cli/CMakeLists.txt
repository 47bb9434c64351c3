# End-to-end: the built binary's exit codes, messages and outputs.
diffeocert_add_test(cli_tests
  SOURCES ../core/test_support.cpp cli_test.cpp shard_merge_cli_test.cpp
  LIBS diffeocert_core nlohmann_json::nlohmann_json)
target_compile_definitions(cli_tests PRIVATE DIFFEOCERT_BINARY="$<TARGET_FILE:diffeocert>"
  DIFFEOCERT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(cli_tests diffeocert)
