#include "verify/data_check.h"

#include <optional>

#include "verify/boundary_clearance.h"

namespace diffeocert::verify {

DataCheckResult CheckData(const DiffeoMap& map, const Normalization& normalization, const Eigen::Vector2d& center,
                          double radius, const LabelledData& data, const WeightErrorBounds* weights) {
  DataCheckResult r;
  std::optional<WeightErrorBounds> own;  // computed on the first claimed violation
  PointBatch y;
  const PointBatch x = normalization.ToModel(Eigen::MatrixXd(data.points));
  map.Evaluate(x, &y);
  for (int i = 0; i < data.size(); ++i) {
    const bool inside = (y.col(i) - center).norm() < radius;
    if (data.label(i) == LabelledData::kSafe) {
      ++r.safe_total;
      r.safe_inside += inside;
      continue;
    }
    ++r.unsafe_total;
    if (!inside) continue;
    ++r.unsafe_inside;
    // A claimed violation must survive the rounding bounds.
    if (!weights) weights = &own.emplace(WeightBoundsFor(map));
    const PointBound b = SoundPointValue(map, x.col(i), 0, weights);
    if ((b.value - center).norm() + b.error < radius) {
      ++r.unsafe_inside_proved;
      if (r.unsafe_inside_indices.size() < 10) r.unsafe_inside_indices.push_back(i);
    }
  }
  r.safe_share = r.safe_total ? static_cast<double>(r.safe_inside) / r.safe_total : 0.0;
  return r;
}

}  // namespace diffeocert::verify
