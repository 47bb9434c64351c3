// Renders the requested reports of one certificate and writes them.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace diffeocert::reports {

// Where to write each report; an empty path means "not requested". "-" means
// standard output (at most one report may use it).
struct ReportPaths {
  std::string json;      // the certificate itself, j.dump(1) + "\n" (as `certify --json`)
  std::string html;      // RenderHtml
  std::string junit;     // RenderJunit
  std::string markdown;  // RenderMarkdown
  std::string figures;   // a folder: each figure as a standalone SVG (figures.h); created if missing
};

// The checks WriteReports makes before rendering (no two reports on one path,
// every destination folder exists, no file path is a folder), for callers that
// want to fail before a long computation. Throws like WriteReports.
void CheckReportPaths(const ReportPaths& paths);

// Renders every requested report first (figures included), then writes each with
// WriteFileAtomically (temporary file + rename). If rendering fails (a
// certificate that is not diffeocert.certificate/1: Error(kDataError)), or two
// reports name the same path (Error(kUsage)), or a destination folder does not
// exist (Error(kNoInput)), nothing is written. A write that fails later (disk
// full, permissions) throws Error(kNoInput); reports written before it stay
// complete, none is left half-written.
void WriteReports(const nlohmann::json& certificate, const ReportPaths& paths);

}  // namespace diffeocert::reports
