// The certificate JSON that `diffeocert report` reads: parse, validate, and
// render every report from it.
#include <nlohmann/json.hpp>

#include "fuzz/fuzz_support.h"
#include <diffeocert/reports/write_reports.h>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace diffeocert;
  fuzz::ExpectAcceptedOrDataError([&] {
    nlohmann::json cert;
    try {
      cert = nlohmann::json::parse(fuzz::AsString(data, size));
    } catch (const nlohmann::json::exception&) {
      return;  // the report command turns this into a data error
    }
    for (auto kind : {reports::ReportKind::kJson, reports::ReportKind::kHtml, reports::ReportKind::kJunit,
                      reports::ReportKind::kMarkdown})
      (void)reports::RenderReport(cert, kind);
  });
  return 0;
}
