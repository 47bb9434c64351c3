#include "reports/write_reports.h"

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
#include "src/safetensors.h"

namespace diffeocert::reports {

namespace {

std::string FolderOf(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  return parent.empty() ? "." : parent.string();
}

}  // namespace

void WriteReports(const nlohmann::json& certificate, const ReportPaths& paths) {
  struct Job {
    const char* what;
    const std::string* path;
    std::string (*render)(const nlohmann::json&);
  };
  const Job jobs[] = {
      {"json", &paths.json, [](const nlohmann::json& c) { return c.dump(1) + "\n"; }},
      {"html", &paths.html, &RenderHtml},
      {"junit", &paths.junit, &RenderJunit},
      {"markdown", &paths.markdown, &RenderMarkdown},
  };

  // Check the paths before rendering anything.
  std::set<std::string> seen;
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
      ThrowNoInput(path + ": cannot write file (folder " + folder + " does not exist)");
    if (std::filesystem::is_directory(path, ec)) ThrowNoInput(path + ": is a directory, not a file");
  }

  // Render everything (and validate the certificate) before writing.
  internal::ValidateCertificate(certificate);
  std::vector<std::pair<const std::string*, std::string>> rendered;
  for (const Job& job : jobs) {
    if (job.path->empty()) continue;
    try {
      rendered.emplace_back(job.path, job.render(certificate));
    } catch (const nlohmann::json::exception& e) {  // e.g. a string that is not UTF-8
      ThrowDataError(std::string("certificate: cannot render the ") + job.what + " report: " + e.what());
    }
  }

  for (const auto& [path, text] : rendered) {
    if (*path == "-") {
      std::cout << text << std::flush;
      if (!std::cout) ThrowNoInput("standard output: write failed");
    } else {
      WriteFileAtomically(*path, text);
    }
  }
}

}  // namespace diffeocert::reports
