#include "reports/write_reports.h"

#include <filesystem>
#include <iostream>
#include <set>
#include <utility>
#include <vector>

#include "reports/figures.h"
#include "reports/html_report.h"
#include "reports/junit_report.h"
#include "reports/markdown_report.h"
#include "reports/report_util.h"
#include "src/error.h"
#include "src/safetensors.h"

namespace diffeocert::reports {

namespace {

std::string FolderOf(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  return parent.empty() ? "." : parent.string();
}

}  // namespace

namespace {

struct Job {
  const char* what;
  const std::string* path;
  std::string (*render)(const nlohmann::json&);
};

std::vector<Job> Jobs(const ReportPaths& paths) {
  return {
      {"json", &paths.json, [](const nlohmann::json& c) { return c.dump(1) + "\n"; }},
      {"html", &paths.html, &RenderHtml},
      {"junit", &paths.junit, &RenderJunit},
      {"markdown", &paths.markdown, &RenderMarkdown},
  };
}

std::string Key(const std::string& path) {
  return path == "-" ? path : std::filesystem::absolute(std::filesystem::path(path)).lexically_normal().string();
}

}  // namespace

void CheckReportPaths(const ReportPaths& paths) {
  std::set<std::string> seen;
  for (const Job& job : Jobs(paths)) {
    const std::string& path = *job.path;
    if (path.empty()) continue;
    if (!seen.insert(Key(path)).second)
      ThrowUsageError(std::string("--") + job.what + ": " + path + " is already the destination of another report");
    if (path == "-") continue;
    std::error_code ec;
    const std::string folder = FolderOf(path);
    if (!std::filesystem::is_directory(folder, ec))
      ThrowNoInput(path + ": cannot write file (folder " + folder + " does not exist)");
    if (std::filesystem::is_directory(path, ec)) ThrowNoInput(path + ": is a directory, not a file");
  }
  if (!paths.figures.empty()) {
    if (paths.figures == "-") ThrowUsageError("--figures: expected a folder, not standard output");
    std::error_code ec;
    if (std::filesystem::exists(paths.figures, ec) && !std::filesystem::is_directory(paths.figures, ec))
      ThrowNoInput(paths.figures + ": --figures needs a folder, this is a file");
    const std::string parent = FolderOf(std::filesystem::path(paths.figures).lexically_normal().string());
    if (!std::filesystem::is_directory(paths.figures, ec) && !std::filesystem::is_directory(parent, ec))
      ThrowNoInput(paths.figures + ": cannot create the figures folder (folder " + parent + " does not exist)");
    for (const Job& job : Jobs(paths))
      if (!job.path->empty() && *job.path != "-" && Key(*job.path) == Key(paths.figures))
        ThrowUsageError(std::string("--figures: ") + paths.figures + " is also the --" + job.what + " file");
  }
}

void WriteReports(const nlohmann::json& certificate, const ReportPaths& paths) {
  CheckReportPaths(paths);

  // Render everything (and validate the certificate) before writing.
  internal::ValidateCertificate(certificate);
  std::vector<std::pair<std::string, std::string>> rendered;
  for (const Job& job : Jobs(paths)) {
    if (job.path->empty()) continue;
    try {
      rendered.emplace_back(*job.path, job.render(certificate));
    } catch (const nlohmann::json::exception& e) {  // e.g. a string that is not UTF-8
      ThrowDataError(std::string("certificate: cannot render the ") + job.what + " report: " + e.what());
    }
  }
  std::vector<std::string> stale;  // figures an earlier run wrote that this certificate does not have
  if (!paths.figures.empty()) {
    std::set<std::string> drawn;
    for (const Figure& f : RenderFigures(certificate, "figure")) {
      rendered.emplace_back((std::filesystem::path(paths.figures) / f.file).string(), StandaloneSvg(f));
      drawn.insert(f.file);
    }
    for (const std::string& file : AllFigureFiles())
      if (!drawn.count(file)) stale.push_back((std::filesystem::path(paths.figures) / file).string());
    std::error_code ec;
    std::filesystem::create_directory(paths.figures, ec);
    if (!std::filesystem::is_directory(paths.figures))
      ThrowNoInput(paths.figures + ": cannot create the figures folder (" + ec.message() + ")");
  }

  for (const auto& [path, text] : rendered) {
    if (path == "-") {
      std::cout << text << std::flush;
      if (!std::cout) ThrowNoInput("standard output: write failed");
    } else {
      WriteFileAtomically(path, text);
    }
  }
  for (const std::string& path : stale) {
    std::error_code ec;
    std::filesystem::remove(path, ec);  // absent is fine
    if (ec) ThrowNoInput(path + ": cannot remove the figure of an earlier run (" + ec.message() + ")");
  }
}

}  // namespace diffeocert::reports
