#include <diffeocert/src/map.h>

#include <algorithm>

namespace diffeocert {

double MaxRelativeResidual(const PointBatch& gx, const PointBatch& z) {
  double worst = 0;
  for (Eigen::Index i = 0; i < z.cols(); ++i)
    worst = std::max(worst, (gx.col(i) - z.col(i)).norm() / std::max(1.0, z.col(i).norm()));
  return worst;
}

PointBatch DiffeoMap::InverseFrom(const PointBatch& z, const PointBatch& x_start, const InverseOptions& options,
                                  InverseStats* stats, StartEvaluation* at_start, PointEvaluation* at_solution) const {
  if (at_start) EvaluateWithJacobian(x_start, &at_start->value, &at_start->jacobian);
  PointBatch x = Inverse(z, options, stats);
  if (at_solution) EvaluateWithJacobian(x, &at_solution->value, &at_solution->jacobian);
  return x;
}

Eigen::VectorXd DiffeoMap::Evaluate(const Eigen::VectorXd& x) const {
  PointBatch y;
  Evaluate(PointBatch(x), &y);
  return y.col(0);
}

Eigen::MatrixXd DiffeoMap::Jacobian(const Eigen::VectorXd& x) const {
  PointBatch y;
  Eigen::MatrixXd J;
  EvaluateWithJacobian(PointBatch(x), &y, &J);
  return Eigen::Map<const Eigen::MatrixXd>(J.data(), dim(), dim());
}

}  // namespace diffeocert

#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/load_map.h>
#include <diffeocert/src/shear_map.h>

namespace diffeocert {

std::unique_ptr<DiffeoMap> LoadMap(const std::string& spec) { return LoadMapWithProvenance(spec).map; }

LoadedMap LoadMapWithProvenance(const std::string& spec) {
  LoadedMap out;
  if (spec == "shear") {
    out.map = std::make_unique<ShearMap>();
    return out;
  }
  BiLipNetParams params;
  {
    // The file's tensors (a double copy of every parameter) are freed before
    // the effective weights are made.
    const TensorFile file =
        ReadSafetensors(spec, [&](const std::string& name) { BiLipNetParams::CheckTensorName(name, spec); });
    out.sha256 = file.sha256;
    out.metadata = file.metadata;
    params = BiLipNetParams::FromTensorFile(file, spec);
  }
  out.map = std::make_unique<BiLipNet>(std::move(params));
  return out;
}

}  // namespace diffeocert
