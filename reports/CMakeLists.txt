# Renderers: certificate JSON, HTML with figures, JUnit XML, Markdown summary.
add_library(diffeocert_reports STATIC
  certificate_json.cpp
  figure_data.cpp
  figures.cpp
  report_text.cpp
  typical_path.cpp
  coverage_advice.cpp
  certificate_reader.cpp
  dynamics_json.cpp
  report_util.cpp
  svg_plot.cpp
  html_report.cpp
  junit_report.cpp
  markdown_report.cpp
  write_reports.cpp
  partial_certificate.cpp
  split_parts.cpp
)
target_include_directories(diffeocert_reports PUBLIC
  $<BUILD_INTERFACE:${DIFFEOCERT_INCLUDE_ROOT}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(diffeocert_reports
  PUBLIC diffeocert_verify nlohmann_json::nlohmann_json)
add_dependencies(diffeocert_reports diffeocert_revision)  # its certificate_json.cpp includes revision.h
