// World <-> model coordinates: x_model = scale .* x_world + offset (per axis).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace diffeocert {

struct Normalization {
  Eigen::VectorXd scale;   // per axis, non-zero
  Eigen::VectorXd offset;  // per axis

  static Normalization Identity(int dim);
  // One number (all axes) or one per axis; throws Error(kUsage) naming `what`.
  static Normalization FromLists(const std::vector<double>& scale, const std::vector<double>& offset, int dim);
  bool is_identity() const;
  Eigen::MatrixXd ToModel(const Eigen::MatrixXd& world) const;  // columns are points
  Eigen::MatrixXd ToWorld(const Eigen::MatrixXd& model) const;
  Eigen::VectorXd ToModel(const Eigen::VectorXd& world) const;
  Eigen::VectorXd ToWorld(const Eigen::VectorXd& model) const;
};

// Parses "a,b,c" into numbers; throws Error(kUsage) "<flag>: ..." on junk.
std::vector<double> ParseNumberList(const std::string& text, const std::string& flag);

}  // namespace diffeocert
