diffeocert_add_test(reports_tests
  SOURCES html_report_test.cpp junit_report_test.cpp markdown_report_test.cpp
          write_reports_test.cpp real_certificate_test.cpp figures_test.cpp typical_path_test.cpp
  LIBS diffeocert_reports diffeocert_geometry diffeocert_core nlohmann_json::nlohmann_json)

# The report in headless Chromium; PNGs decoded with Debian's libpng.
find_package(PNG)
if(PNG_FOUND)
  diffeocert_add_test(report_screenshot_tests
    SOURCES screenshot_test.cpp
    LIBS diffeocert_core nlohmann_json::nlohmann_json PNG::PNG)
  target_compile_definitions(report_screenshot_tests PRIVATE DIFFEOCERT_BINARY="$<TARGET_FILE:diffeocert>"
                                                             DIFFEOCERT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(report_screenshot_tests diffeocert)
else()
  message(WARNING "diffeocert: libpng not found, no report screenshot test (Debian package libpng-dev)")
endif()

# The figures of a sphere-world certificate (the shipped room model certified
# through api/, as `certify --html` does).
diffeocert_add_test(sphere_world_figures_tests
  SOURCES sphere_world_figures_test.cpp
  LIBS diffeocert_api diffeocert_reports diffeocert_geometry diffeocert_core nlohmann_json::nlohmann_json)
target_compile_definitions(sphere_world_figures_tests PRIVATE DIFFEOCERT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
