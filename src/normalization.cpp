#include <diffeocert/src/normalization.h>

#include <cmath>
#include <sstream>

#include <diffeocert/src/error.h>
#include <diffeocert/src/parse_number.h>

namespace diffeocert {

Normalization Normalization::Identity(int dim) {
  return Normalization{Eigen::VectorXd::Ones(dim), Eigen::VectorXd::Zero(dim)};
}

Normalization Normalization::FromLists(const std::vector<double>& scale, const std::vector<double>& offset, int dim) {
  auto expand = [dim](const std::vector<double>& v, double fallback, const char* what) {
    Eigen::VectorXd out = Eigen::VectorXd::Constant(dim, fallback);
    if (v.size() == 1)
      out.setConstant(v[0]);
    else if (static_cast<int>(v.size()) == dim)
      out = Eigen::Map<const Eigen::VectorXd>(v.data(), dim);
    else if (!v.empty())
      ThrowUsageError(std::string(what) + ": expected 1 or " + std::to_string(dim) + " numbers, got " +
                      std::to_string(v.size()));
    for (int i = 0; i < dim; ++i)
      if (!std::isfinite(out(i))) ThrowUsageError(std::string(what) + ": values must be finite");
    return out;
  };
  Normalization n{expand(scale, 1.0, "--input-scale"), expand(offset, 0.0, "--input-offset")};
  for (int i = 0; i < dim; ++i)
    if (n.scale(i) == 0.0) ThrowUsageError("--input-scale: values must be non-zero");
  return n;
}

bool Normalization::is_identity() const { return (scale.array() == 1.0).all() && (offset.array() == 0.0).all(); }

Eigen::MatrixXd Normalization::ToModel(const Eigen::MatrixXd& world) const {
  return (world.array().colwise() * scale.array()).colwise() + offset.array();
}
Eigen::MatrixXd Normalization::ToWorld(const Eigen::MatrixXd& model) const {
  return (model.array().colwise() - offset.array()).colwise() / scale.array();
}
Eigen::VectorXd Normalization::ToModel(const Eigen::VectorXd& world) const {
  return world.cwiseProduct(scale) + offset;
}
Eigen::VectorXd Normalization::ToWorld(const Eigen::VectorXd& model) const {
  return (model - offset).cwiseQuotient(scale);
}

std::vector<double> ParseNumberList(const std::string& text, const std::string& flag) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    double v = 0;
    switch (ParseDouble(item, &v)) {
      case NumberStatus::kOk:
        if (!std::isfinite(v)) ThrowUsageError(flag + ": \"" + item + "\" is not a finite number");
        out.push_back(v);
        break;
      case NumberStatus::kOutOfRange:
        ThrowUsageError(flag + ": \"" + item + "\" is beyond the range of double precision");
      default:
        ThrowUsageError(flag + ": \"" + item + "\" is not a number");
    }
  }
  // getline drops a trailing empty field: "1," is one number and junk.
  if (!text.empty() && text.back() == ',') ThrowUsageError(flag + ": trailing comma in \"" + text + "\"");
  if (out.empty()) ThrowUsageError(flag + ": expected a comma-separated list of numbers");
  return out;
}

}  // namespace diffeocert
