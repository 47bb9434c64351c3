// diffeocert report: re-render a certificate's reports (HTML, JUnit, Markdown)
// without re-running the proof, e.g. in a later CI step.
#include "cli/cli_support.h"
#include <diffeocert/reports/write_reports.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/safetensors.h>

namespace diffeocert::cli {

Command AddReportCommand(CLI::App& root) {
  auto* app = root.add_subcommand("report", "Render HTML / JUnit / Markdown reports from a certificate JSON");
  struct Flags {
    std::string certificate;
    ReportFlags reports;
  };
  auto f = std::make_shared<Flags>();
  app->add_option("--certificate", f->certificate, "Certificate JSON written by `certify --json`")->required();
  f->reports.Add(app);
  return {app, [=]() {
            if (!f->reports.Any())
              ThrowUsageError("report: give at least one of --html, --junit, --markdown, --figures");
            CheckOutputsAreNotInputs({{"--certificate", f->certificate}}, f->reports.Files(""));
            nlohmann::json cert;
            try {
              cert = nlohmann::json::parse(ReadFileToString(f->certificate));
            } catch (const nlohmann::json::exception& e) {
              ThrowDataError(f->certificate + ": not valid JSON (" + std::string(e.what()).substr(0, 100) + ")");
            }
            reports::WriteReports(cert, f->reports.Paths(""));
            // The gate's exit code follows the certificate's verdict.
            const std::string verdict = cert.value("verdict", "");
            return verdict == "certified" ? 0 : verdict == "violated" ? 1 : 2;
          }};
}

}  // namespace diffeocert::cli
