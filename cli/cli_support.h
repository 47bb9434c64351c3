// Shared pieces of the CLI commands: output, flag parsing, model opening.
#pragma once

#include <CLI/CLI.hpp>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include <diffeocert/api/model_normalization.h>
#include <diffeocert/api/output_paths.h>
#include <diffeocert/reports/write_reports.h>
#include <diffeocert/src/map.h>
#include <diffeocert/src/normalization.h>

namespace diffeocert::cli {

// Each command's action returns the process exit code.
using Action = std::function<int()>;
struct Command {
  CLI::App* app = nullptr;
  Action action;
};

// Writes `j` to `path` (src/file_io.h: atomic replace, or through to a
// device), or pretty-prints it to stdout when empty or "-".
void WriteJson(const nlohmann::json& j, const std::string& path);
nlohmann::json ToJson(const Eigen::VectorXd& v);
nlohmann::json PointsToJson(const Eigen::MatrixXd& columns);  // [[x, y], ...]

// "X,Y" -> a point; throws Error(kUsage) naming the flag.
Eigen::Vector2d ParsePoint2(const std::string& text, const std::string& flag);

// --input-scale / --input-offset as given on the command line.
struct NormalizationFlags {
  std::string scale, offset;
  void Add(CLI::App* app);
  Normalization Resolve(int dim, const Normalization& fallback) const;
};

// The world-to-model normalisation of a command that takes world points:
// the flags over the model's own metadata (src/model_metadata.h) over
// `fallback` (a scenario's, or the identity), as certify resolves it;
// `source` says which ("flags", "model metadata", or `fallback_source`).
using ResolvedNormalization = api::ResolvedNormalization;
ResolvedNormalization ResolveModelNormalization(const NormalizationFlags& flags, const DiffeoMap& map,
                                                const std::string& model_path,
                                                const std::optional<Normalization>& fallback = std::nullopt,
                                                const std::string& fallback_source = "identity (default)");
nlohmann::json NormalizationJson(const ResolvedNormalization& n);

// One line for a command-line error, e.g. "certify: unknown flag --radious
// (did you mean --radius?); see diffeocert certify --help".
std::string DescribeParseError(CLI::App& root, const CLI::ParseError& error);
// Levenshtein distance, for "did you mean" suggestions.
int EditDistance(const std::string& a, const std::string& b);

// A file named on the command line, and outputs checked against inputs
// (api/output_paths.h).
using api::CheckOutputsAreNotInputs;
using api::NamedPath;

// The report outputs that certify, merge and report share, declared once:
// --html, --junit, --markdown, --markdown-append, --figures (--json is each
// command's own).
struct ReportFlags {
  std::string html, junit, markdown, figures;
  bool markdown_append = false;
  void Add(CLI::App* app);
  bool Any() const { return !html.empty() || !junit.empty() || !markdown.empty() || !figures.empty(); }
  // The outputs that draw figures (the HTML report, the SVG folder): only
  // they make certify and merge compute the figures' data.
  bool DrawsFigures() const { return !html.empty() || !figures.empty(); }
  // What WriteReports takes, the certificate's JSON at `json` ("" = not written).
  reports::ReportPaths Paths(const std::string& json) const;
  // The single-file outputs with `json`'s, for CheckOutputsAreNotInputs
  // (figures is a folder; empty paths are skipped there).
  std::vector<NamedPath> Files(const std::string& json) const;
};

// --threads N, checked against [1, kMaxThreads] by CLI11 (exit 64 with the range).
inline constexpr int kMaxThreads = 1024;
CLI::Option* AddThreadsOption(CLI::App* app, int* threads, const std::string& help);

Command AddInfoCommand(CLI::App& root);
Command AddEvalCommand(CLI::App& root);
Command AddInverseCommand(CLI::App& root);
Command AddCertifyCommand(CLI::App& root);
Command AddTrainCommand(CLI::App& root);
Command AddEvaluateCommand(CLI::App& root);
Command AddPlanCommand(CLI::App& root);
Command AddReportCommand(CLI::App& root);
nlohmann::json ArchitectureJson(const DiffeoMap& map);

}  // namespace diffeocert::cli
