// Shared pieces of the CLI commands: output, flag parsing, model opening.
#pragma once

#include <CLI/CLI.hpp>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "src/map.h"
#include "src/normalization.h"

namespace diffeocert::cli {

// Each command's action returns the process exit code.
using Action = std::function<int()>;
struct Command {
  CLI::App* app = nullptr;
  Action action;
};

// Writes `j` to `path` atomically, or pretty-prints it to stdout when empty.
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
