// The report job (api/report_job.h).
#include <diffeocert/api/report_job.h>

#include <diffeocert/src/error.h>
#include <diffeocert/src/file_io.h>

namespace diffeocert::api {

bool ReportJob::IsValid(std::string* error) const {
  if (!paths.html.empty() || !paths.junit.empty() || !paths.markdown.empty() || !paths.figures.empty()) return true;
  if (error) *error = "report: give at least one of --html, --junit, --markdown, --figures";
  return false;
}

nlohmann::json ResolveReport(const ReportJob& job) {
  std::string why;
  if (!job.IsValid(&why)) ThrowUsageError(why);
  try {
    return nlohmann::json::parse(ReadFileToString(job.certificate));
  } catch (const nlohmann::json::exception& e) {
    ThrowDataError(job.certificate + ": not valid JSON (" + std::string(e.what()).substr(0, 100) + ")");
  }
}

void RunReport(const ReportJob& job, const nlohmann::json& certificate) {
  reports::ReportPaths paths = job.paths;
  paths.json.clear();
  reports::WriteReports(certificate, paths);
}

int FinishReport(const nlohmann::json& certificate) {
  const std::string verdict = certificate.is_object() ? certificate.value("verdict", "") : "";
  return verdict == "certified" ? 0 : verdict == "violated" ? 1 : 2;
}

int RunReportJob(const ReportJob& job) {
  const nlohmann::json certificate = ResolveReport(job);
  RunReport(job, certificate);
  return FinishReport(certificate);
}

}  // namespace diffeocert::api
