// diffeocert report: re-render a certificate's reports (HTML, JUnit, Markdown)
// without re-running the proof, e.g. in a later CI step.
#include "cli/cli_support.h"
#include "reports/write_reports.h"
#include "src/error.h"
#include "src/safetensors.h"

namespace diffeocert::cli {

Command AddReportCommand(CLI::App& root) {
  auto* app = root.add_subcommand("report", "Render HTML / JUnit / Markdown reports from a certificate JSON");
  struct Flags {
    std::string certificate, html, junit, markdown, figures;
  };
  auto f = std::make_shared<Flags>();
  app->add_option("--certificate", f->certificate, "Certificate JSON written by `certify --json`")->required();
  app->add_option("--html", f->html, "HTML report with figures");
  app->add_option("--junit", f->junit, "JUnit XML");
  app->add_option("--markdown", f->markdown, "Markdown summary");
  app->add_option("--figures", f->figures, "Write each figure as a standalone SVG into this folder");
  return {app, [=]() {
            if (f->html.empty() && f->junit.empty() && f->markdown.empty() && f->figures.empty())
              ThrowUsageError("report: give at least one of --html, --junit, --markdown, --figures");
            nlohmann::json cert;
            try {
              cert = nlohmann::json::parse(ReadFileToString(f->certificate));
            } catch (const nlohmann::json::exception& e) {
              ThrowDataError(f->certificate + ": not valid JSON (" + std::string(e.what()).substr(0, 100) + ")");
            }
            reports::WriteReports(cert, reports::ReportPaths{"", f->html, f->junit, f->markdown, f->figures});
            // The gate's exit code follows the certificate's verdict.
            const std::string verdict = cert.value("verdict", "");
            return verdict == "certified" ? 0 : verdict == "violated" ? 1 : 2;
          }};
}

}  // namespace diffeocert::cli
