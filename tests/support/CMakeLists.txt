# The test-support library (tests/support/test_support.h, test_models.h).
add_library(diffeocert_test_support STATIC test_support.cpp)
target_include_directories(diffeocert_test_support PUBLIC ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(diffeocert_test_support PUBLIC diffeocert_core GTest::gtest nlohmann_json::nlohmann_json)
# The paths of this checkout: for tests only, never in an installed header.
target_compile_definitions(diffeocert_test_support PRIVATE DIFFEOCERT_TEST_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                           DIFFEOCERT_SHARED_DIR="${DIFFEOCERT_SHARED_DIR}")

# The soundness campaign (tests/support/soundness_campaign.h): random models,
# polygons and radii against an independent long-double evaluation. No
# GoogleTest inside: bench/ runs larger campaigns with the same code.
add_library(diffeocert_campaign STATIC soundness_campaign.cpp tamper_campaign.cpp)
target_include_directories(diffeocert_campaign PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(diffeocert_campaign PUBLIC diffeocert_verify diffeocert_geometry diffeocert_core
                      nlohmann_json::nlohmann_json)
