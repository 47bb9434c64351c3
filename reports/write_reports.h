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
  // Append the Markdown summary instead of replacing the file. Also done
  // when `markdown` is the file $GITHUB_STEP_SUMMARY names: GitHub collects
  // every step's summary there, and replacing it would wipe earlier steps'.
  bool markdown_append = false;
};

// The checks WriteReports makes before rendering (no two reports on one file,
// every destination folder exists, no file path is a folder, the figures
// path is a folder or can be created), for callers that want to fail before a
// long computation. Throws like WriteReports.
void CheckReportPaths(const ReportPaths& paths);

// Renders every requested report first (figures included), then writes each
// with WriteFileAtomically (src/file_io.h: temporary file + rename, or straight
// through to a device such as /dev/null). If rendering fails (a certificate
// that is not diffeocert.certificate/1: Error(kDataError)), or two reports
// name the same file (Error(kUsage)), or a destination folder does not exist
// or a destination is a directory (Error(kCantCreate)), nothing is written. A
// write that fails later (disk full, /dev/full) throws Error(kCantCreate)
// naming the path; reports written before it stay complete, none is left
// half-written.
void WriteReports(const nlohmann::json& certificate, const ReportPaths& paths);

// One report's text, as WriteReports renders it: Error(kDataError) if the
// certificate is not a diffeocert.certificate/1 or cannot be rendered (a
// string that is not UTF-8...). The `report` command's whole parsing path,
// which fuzz/certificate_fuzzer.cpp exercises.
enum class ReportKind { kJson, kHtml, kJunit, kMarkdown };
std::string RenderReport(const nlohmann::json& certificate, ReportKind kind);

}  // namespace diffeocert::reports
