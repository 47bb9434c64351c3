#include <diffeocert/reports/write_reports.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>
#include <set>
#include <utility>
#include <vector>

#include <diffeocert/reports/figures.h>
#include <diffeocert/reports/html_report.h>
#include <diffeocert/reports/junit_report.h>
#include <diffeocert/reports/markdown_report.h>
#include <diffeocert/reports/report_util.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/file_io.h>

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

struct Job {
  const char* what;
  const std::string* path;
  ReportKind kind;
};

std::vector<Job> Jobs(const ReportPaths& paths) {
  return {
      {"json", &paths.json, ReportKind::kJson},
      {"html", &paths.html, ReportKind::kHtml},
      {"junit", &paths.junit, ReportKind::kJunit},
      {"markdown", &paths.markdown, ReportKind::kMarkdown},
  };
}

std::string Key(const std::string& path) {
  return path == "-" ? path : std::filesystem::absolute(std::filesystem::path(path)).lexically_normal().string();
}

}  // namespace

std::string RenderReport(const nlohmann::json& certificate, ReportKind kind) {
  internal::ValidateCertificate(certificate);
  static const char* kNames[] = {"json", "html", "junit", "markdown"};
  try {
    switch (kind) {
      case ReportKind::kJson:
        return certificate.dump(1) + "\n";
      case ReportKind::kHtml:
        return RenderHtml(certificate);
      case ReportKind::kJunit:
        return RenderJunit(certificate);
      case ReportKind::kMarkdown:
        return RenderMarkdown(certificate);
    }
  } catch (const nlohmann::json::exception& e) {  // e.g. a string that is not UTF-8
    ThrowDataError(std::string("certificate: cannot render the ") + kNames[static_cast<int>(kind)] +
                   " report: " + e.what());
  }
  ThrowInternal("unknown report kind");
}

void CheckReportPaths(const ReportPaths& paths) {
  std::set<std::string> seen;
  std::vector<FileIdentity> regular;  // existing regular destinations, to catch two names for one file
  for (const Job& job : Jobs(paths)) {
    const std::string& path = *job.path;
    if (path.empty()) continue;
    if (!seen.insert(Key(path)).second)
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
  if (!paths.figures.empty()) {
    if (paths.figures == "-") ThrowUsageError("--figures: expected a folder, not standard output");
    std::error_code ec;
    if (std::filesystem::exists(paths.figures, ec) && !std::filesystem::is_directory(paths.figures, ec))
      ThrowOutputError(paths.figures + ": --figures needs a folder, this is a file");
    const std::string parent = FolderOf(std::filesystem::path(paths.figures).lexically_normal().string());
    if (!std::filesystem::is_directory(paths.figures, ec) && !std::filesystem::is_directory(parent, ec))
      ThrowOutputError(paths.figures + ": cannot create the figures folder (folder " + parent + " does not exist)");
    for (const Job& job : Jobs(paths))
      if (!job.path->empty() && *job.path != "-" && Key(*job.path) == Key(paths.figures))
        ThrowUsageError(std::string("--figures: ") + paths.figures + " is also the --" + job.what + " file");
  }
}

void WriteReports(const nlohmann::json& certificate, const ReportPaths& paths) {
  CheckReportPaths(paths);

  // Render everything (and validate the certificate) before writing.
  internal::ValidateCertificate(certificate);
  struct Output {
    std::string path;
    std::string text;
    bool append;
  };
  const bool append_markdown = paths.markdown_append || IsStepSummary(paths.markdown);
  std::vector<Output> rendered;
  for (const Job& job : Jobs(paths))
    if (!job.path->empty())
      rendered.push_back(
          {*job.path, RenderReport(certificate, job.kind), job.kind == ReportKind::kMarkdown && append_markdown});
  std::vector<std::string> stale;  // figures an earlier run wrote that this certificate does not have
  if (!paths.figures.empty()) {
    std::set<std::string> drawn;
    for (const Figure& f : RenderFigures(certificate, "figure")) {
      rendered.push_back({(std::filesystem::path(paths.figures) / f.file).string(), StandaloneSvg(f), false});
      drawn.insert(f.file);
    }
    for (const std::string& file : AllFigureFiles())
      if (!drawn.count(file)) stale.push_back((std::filesystem::path(paths.figures) / file).string());
    std::error_code ec;
    std::filesystem::create_directory(paths.figures, ec);
    if (!std::filesystem::is_directory(paths.figures))
      ThrowOutputError(paths.figures + ": cannot create the figures folder (" + ec.message() + ")");
  }

  for (const Output& out : rendered) {
    if (out.path == "-") {
      WriteStdout(out.text);
    } else if (out.append) {
      AppendToFile(out.path, out.text);
    } else {
      WriteFileAtomically(out.path, out.text);
    }
  }
  for (const std::string& path : stale) {
    std::error_code ec;
    std::filesystem::remove(path, ec);  // absent is fine
    if (ec) ThrowOutputError(path + ": cannot remove the figure of an earlier run (" + ec.message() + ")");
  }
}

}  // namespace diffeocert::reports
