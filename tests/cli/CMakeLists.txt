# End-to-end: the built binary's exit codes, messages and outputs.
diffeocert_add_test(cli_tests
  SOURCES cli_test.cpp plan_cli_test.cpp certify_property_test.cpp report_bounds_test.cpp bad_inputs_test.cpp determinism_test.cpp shard_merge_cli_test.cpp
          plan_shard_cli_test.cpp
  LIBS diffeocert_core nlohmann_json::nlohmann_json)
target_compile_definitions(cli_tests PRIVATE DIFFEOCERT_BINARY="$<TARGET_FILE:diffeocert>"
                                             DIFFEOCERT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(cli_tests diffeocert)
# The soundness campaign's CLI side: merges of tampered and stale parts, plans
# from tampered certificates (a few random cases).
diffeocert_add_test(trust_campaign_tests
  SOURCES trust_campaign_test.cpp
  LIBS diffeocert_campaign diffeocert_geometry diffeocert_core nlohmann_json::nlohmann_json)
target_compile_definitions(trust_campaign_tests PRIVATE DIFFEOCERT_BINARY="$<TARGET_FILE:diffeocert>"
                                                        DIFFEOCERT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(trust_campaign_tests diffeocert)
# `diffeocert train` end to end: output checks, progress, interrupt and resume.
diffeocert_add_test(train_cli_tests
  SOURCES train_cli_test.cpp
  LIBS diffeocert_core nlohmann_json::nlohmann_json)
target_compile_definitions(train_cli_tests PRIVATE DIFFEOCERT_BINARY="$<TARGET_FILE:diffeocert>")
add_dependencies(train_cli_tests diffeocert)
# A map of one's own (issue 27): train without a configuration, info, certify's defaults, coverage, speed.
diffeocert_add_test(own_map_cli_tests
  SOURCES own_map_cli_test.cpp
  LIBS diffeocert_core nlohmann_json::nlohmann_json)
target_compile_definitions(own_map_cli_tests PRIVATE DIFFEOCERT_BINARY="$<TARGET_FILE:diffeocert>")
add_dependencies(own_map_cli_tests diffeocert)
# Sphere worlds end to end (issue 26): metadata, property file, flag; refusals; a planted ring violation.
diffeocert_add_test(sphere_world_cli_tests
  SOURCES sphere_world_cli_test.cpp
  LIBS diffeocert_campaign diffeocert_core nlohmann_json::nlohmann_json)
target_compile_definitions(sphere_world_cli_tests PRIVATE DIFFEOCERT_BINARY="$<TARGET_FILE:diffeocert>")
add_dependencies(sphere_world_cli_tests diffeocert)
# plan --certificate on a sphere-world certificate (issue 26, "Planning in Z").
diffeocert_add_test(sphere_world_plan_cli_tests
  SOURCES sphere_world_plan_cli_test.cpp
  LIBS diffeocert_geometry diffeocert_core nlohmann_json::nlohmann_json)
target_compile_definitions(sphere_world_plan_cli_tests PRIVATE DIFFEOCERT_BINARY="$<TARGET_FILE:diffeocert>"
                                                               DIFFEOCERT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(sphere_world_plan_cli_tests diffeocert)
