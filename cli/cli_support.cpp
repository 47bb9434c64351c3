#include "cli/cli_support.h"

#include <iostream>

#include "src/error.h"
#include "src/safetensors.h"

namespace diffeocert::cli {

void WriteJson(const nlohmann::json& j, const std::string& path) {
  const std::string text = j.dump(1) + "\n";
  if (path.empty() || path == "-") {
    std::cout << text;
  } else {
    WriteFileAtomically(path, text);
  }
}

nlohmann::json ToJson(const Eigen::VectorXd& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

nlohmann::json PointsToJson(const Eigen::MatrixXd& columns) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index i = 0; i < columns.cols(); ++i) out.push_back(ToJson(columns.col(i)));
  return out;
}

Eigen::Vector2d ParsePoint2(const std::string& text, const std::string& flag) {
  const std::vector<double> v = ParseNumberList(text, flag);
  if (v.size() != 2) ThrowUsageError(flag + ": expected two numbers X,Y");
  return Eigen::Vector2d(v[0], v[1]);
}

void NormalizationFlags::Add(CLI::App* app) {
  app->add_option("--input-scale", scale,
                  "x_model = scale * x_world + offset; one number or one per axis (comma-separated)");
  app->add_option("--input-offset", offset, "see --input-scale");
}

Normalization NormalizationFlags::Resolve(int dim, const Normalization& fallback) const {
  if (scale.empty() && offset.empty()) return fallback;
  const std::vector<double> s = scale.empty() ? std::vector<double>{} : ParseNumberList(scale, "--input-scale");
  const std::vector<double> o = offset.empty() ? std::vector<double>{} : ParseNumberList(offset, "--input-offset");
  Normalization base = fallback;
  Normalization given = Normalization::FromLists(s, o, dim);
  if (!scale.empty()) base.scale = given.scale;
  if (!offset.empty()) base.offset = given.offset;
  return base;
}

}  // namespace diffeocert::cli
