// diffeocert report: re-render a certificate's reports (HTML, JUnit, Markdown)
// without re-running the proof, e.g. in a later CI step; the flags become an
// api::ReportJob (api/report_job.h).
#include "cli/cli_support.h"
#include <diffeocert/api/report_job.h>
#include <diffeocert/src/error.h>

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
            api::ReportJob job;
            job.certificate = f->certificate;
            job.paths = f->reports.Paths("");
            std::string why;
            if (!job.IsValid(&why)) ThrowUsageError(why);
            CheckOutputsAreNotInputs({{"--certificate", f->certificate}}, f->reports.Files(""));
            // The gate's exit code follows the certificate's verdict.
            return api::RunReportJob(job);
          }};
}

}  // namespace diffeocert::cli
