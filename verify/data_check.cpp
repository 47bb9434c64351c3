#include <diffeocert/verify/data_check.h>

#include <diffeocert/verify/rounding.h>

namespace diffeocert::verify {

DataCheckResult CheckData(const MapEnclosure& enclosure, const Normalization& normalization,
                          const Eigen::Vector2d& center, double radius, const LabelledData& data,
                          const std::vector<SphereWorldDisk>& disks) {
  const DiffeoMap& map = enclosure.map();
  DataCheckResult r;
  PointBatch y;
  const PointBatch x = normalization.ToModel(Eigen::MatrixXd(data.points));
  map.Evaluate(x, &y);
  for (int i = 0; i < data.size(); ++i) {
    bool inside = (y.col(i) - center).norm() < radius;
    for (const SphereWorldDisk& d : disks) inside = inside && (y.col(i) - d.center).norm() >= d.radius;
    if (data.label(i) == LabelledData::kSafe) {
      ++r.safe_total;
      r.safe_inside += inside;
      continue;
    }
    ++r.unsafe_total;
    if (!inside) continue;
    ++r.unsafe_inside;
    // A claimed violation must survive the rounding bounds.
    const PointBound b = enclosure.EnclosePoint(x.col(i), 0);
    bool proved = (b.value - center).norm() + b.error < radius;
    for (const SphereWorldDisk& d : disks)
      proved = proved && RoundDown(RoundDown((b.value - d.center).norm(), 5) - b.error, 1) >= d.radius;
    if (proved) {
      ++r.unsafe_inside_proved;
      if (r.unsafe_inside_indices.size() < 10) r.unsafe_inside_indices.push_back(i);
    }
  }
  r.safe_share = r.safe_total ? static_cast<double>(r.safe_inside) / r.safe_total : 0.0;
  return r;
}

}  // namespace diffeocert::verify
