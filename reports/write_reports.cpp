#include "reports/write_reports.h"

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <set>
#include <utility>
#include <vector>

#include "reports/html_report.h"
#include "reports/junit_report.h"
#include "reports/markdown_report.h"
#include "reports/report_util.h"
#include "src/error.h"
#include "src/file_io.h"

namespace diffeocert::reports {

namespace {

std::string FolderOf(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  return parent.empty() ? "." : parent.string();
}

// True if `path` is the file $GITHUB_STEP_SUMMARY names (the same file, or
// the same path when it does not exist yet).
bool IsStepSummary(const std::string& path) {
  const char* summary = std::getenv("GITHUB_STEP_SUMMARY");
  if (path.empty() || path == "-" || !summary || !*summary) return false;
  if (path == summary) return true;
  const std::optional<FileIdentity> a = IdentifyFile(path), b = IdentifyFile(summary);
  return a && b && *a == *b;
}

}  // namespace

std::string RenderReport(const nlohmann::json& certificate, ReportKind kind) {
  internal::ValidateCertificate(certificate);
  static const char* kNames[] = {"json", "html", "junit", "markdown"};
  try {
    switch (kind) {
      case ReportKind::kJson: return certificate.dump(1) + "\n";
      case ReportKind::kHtml: return RenderHtml(certificate);
      case ReportKind::kJunit: return RenderJunit(certificate);
      case ReportKind::kMarkdown: return RenderMarkdown(certificate);
    }
  } catch (const nlohmann::json::exception& e) {  // e.g. a string that is not UTF-8
    ThrowDataError(std::string("certificate: cannot render the ") + kNames[static_cast<int>(kind)] +
                   " report: " + e.what());
  }
  ThrowInternal("unknown report kind");
}

void WriteReports(const nlohmann::json& certificate, const ReportPaths& paths) {
  struct Job {
    const char* what;
    const std::string* path;
    ReportKind kind;
  };
  const Job jobs[] = {
      {"json", &paths.json, ReportKind::kJson},
      {"html", &paths.html, ReportKind::kHtml},
      {"junit", &paths.junit, ReportKind::kJunit},
      {"markdown", &paths.markdown, ReportKind::kMarkdown},
  };

  // Check the paths before rendering anything.
  std::set<std::string> seen;
  std::vector<FileIdentity> regular;  // existing regular destinations, to catch two names for one file
  for (const Job& job : jobs) {
    const std::string& path = *job.path;
    if (path.empty()) continue;
    const std::string key =
        path == "-" ? path : std::filesystem::absolute(std::filesystem::path(path)).lexically_normal().string();
    if (!seen.insert(key).second)
      ThrowUsageError(std::string("--") + job.what + ": " + path + " is already the destination of another report");
    if (path == "-") continue;
    std::error_code ec;
    const std::string folder = FolderOf(path);
    if (!std::filesystem::is_directory(folder, ec))
      ThrowOutputError(path + ": cannot write file (folder " + folder + " does not exist)");
    if (std::filesystem::is_directory(path, ec)) ThrowOutputError(path + ": is a directory, not a file");
    if (std::filesystem::is_regular_file(path, ec)) {
      const std::optional<FileIdentity> id = IdentifyFile(path);
      for (const FileIdentity& other : regular)
        if (id == other)
          ThrowUsageError(std::string("--") + job.what + ": " + path + " is the same file as another report's");
      if (id) regular.push_back(*id);
    }
  }

  // Render everything (and validate the certificate) before writing.
  internal::ValidateCertificate(certificate);
  std::vector<std::pair<const std::string*, std::string>> rendered;
  for (const Job& job : jobs)
    if (!job.path->empty()) rendered.emplace_back(job.path, RenderReport(certificate, job.kind));

  const bool append_markdown = paths.markdown_append || IsStepSummary(paths.markdown);
  for (const auto& [path, text] : rendered) {
    if (*path == "-") {
      WriteStdout(text);
    } else if (path == &paths.markdown && append_markdown) {
      AppendToFile(*path, text);
    } else {
      WriteFileAtomically(*path, text);
    }
  }
}

}  // namespace diffeocert::reports
