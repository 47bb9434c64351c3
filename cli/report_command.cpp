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
    bool markdown_append = false;
  };
  auto f = std::make_shared<Flags>();
  app->add_option("--certificate", f->certificate, "Certificate JSON written by `certify --json`")->required();
  app->add_option("--html", f->html, "HTML report with figures");
  app->add_option("--junit", f->junit, "JUnit XML");
  app->add_option("--markdown", f->markdown, "Markdown summary (appends when it is $GITHUB_STEP_SUMMARY)");
  app->add_flag("--markdown-append", f->markdown_append, "Append the Markdown summary instead of replacing the file");
  app->add_option("--figures", f->figures, "Write each figure as a standalone SVG into this folder");
  return {app, [=]() {
            if (f->html.empty() && f->junit.empty() && f->markdown.empty() && f->figures.empty())
              ThrowUsageError("report: give at least one of --html, --junit, --markdown, --figures");
            CheckOutputsAreNotInputs({{"--certificate", f->certificate}},
                                     {{"--html", f->html}, {"--junit", f->junit}, {"--markdown", f->markdown}});
            nlohmann::json cert;
            try {
              cert = nlohmann::json::parse(ReadFileToString(f->certificate));
            } catch (const nlohmann::json::exception& e) {
              ThrowDataError(f->certificate + ": not valid JSON (" + std::string(e.what()).substr(0, 100) + ")");
            }
            reports::ReportPaths paths{"", f->html, f->junit, f->markdown, f->figures};
            paths.markdown_append = f->markdown_append;
            reports::WriteReports(cert, paths);
            // The gate's exit code follows the certificate's verdict.
            const std::string verdict = cert.value("verdict", "");
            return verdict == "certified" ? 0 : verdict == "violated" ? 1 : 2;
          }};
}

}  // namespace diffeocert::cli
