# Renderers: certificate JSON, HTML with figures, JUnit XML, Markdown summary.
add_library(diffeocert_reports STATIC
  certificate_json.cpp
  report_util.cpp
  html_report.cpp
  junit_report.cpp
  markdown_report.cpp
  write_reports.cpp
  partial_certificate.cpp
)
target_include_directories(diffeocert_reports PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(diffeocert_reports
  PUBLIC diffeocert_verify nlohmann_json::nlohmann_json)
