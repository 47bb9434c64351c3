diffeocert_add_test(reports_tests
  SOURCES html_report_test.cpp junit_report_test.cpp markdown_report_test.cpp
          write_reports_test.cpp real_certificate_test.cpp
  LIBS diffeocert_reports diffeocert_geometry diffeocert_core nlohmann_json::nlohmann_json)
