// `report` as a job: a certificate's reports (HTML, JUnit, Markdown, the
// figures as SVG files) rendered again from its JSON, without re-running the
// proof (e.g. in a later CI step). ResolveReport reads the certificate,
// RunReport writes the reports (reports/write_reports.h), FinishReport gives
// the gate's exit code from the certificate's verdict.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include <diffeocert/reports/write_reports.h>

namespace diffeocert::api {

struct ReportJob {
  std::string certificate;     // the JSON `certify --json` writes
  reports::ReportPaths paths;  // paths.json is not used: the certificate is an input here

  // False with a one-line message when no report is asked for.
  bool IsValid(std::string* error) const;
};

// Throws Error(kUsage) for an invalid job, Error(kNoInput) for a missing or
// unreadable certificate, Error(kDataError) for one that is not JSON.
nlohmann::json ResolveReport(const ReportJob& job);
// Writes the reports (Error(kCantCreate) when one cannot be written).
void RunReport(const ReportJob& job, const nlohmann::json& certificate);
// 0 certified, 1 violated, 2 otherwise (inconclusive, or no verdict).
int FinishReport(const nlohmann::json& certificate);
// Resolve, run, finish: the exit code.
int RunReportJob(const ReportJob& job);

}  // namespace diffeocert::api
