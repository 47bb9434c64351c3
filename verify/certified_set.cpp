#include <diffeocert/verify/certified_set.h>

#include <diffeocert/src/error.h>
#include <diffeocert/verify/rounding.h>

namespace diffeocert::verify {

double NormalizationRoundingBound(const Normalization& n, const Eigen::Vector2d& w) {
  // Same bound as the boundary edges' (boundary_clearance.cpp): |fl(s x + o) - (s x + o)| <= gamma_2 (|s x| + |o|).
  return RoundUp(Gamma(2) * (n.scale.cwiseAbs().cwiseProduct(w.cwiseAbs()) + n.offset.cwiseAbs()).norm(), 4);
}

Membership CheckInCertifiedSet(const DiffeoMap& map, const Normalization& normalization, const Eigen::Vector2d& center,
                               double radius, const Eigen::Vector2d& x_world) {
  return CheckInCertifiedSet(*MapEnclosure::For(map), normalization, center, radius, x_world);
}

Membership CheckInCertifiedSet(const MapEnclosure& enclosure, const Normalization& normalization,
                               const Eigen::Vector2d& center, double radius, const Eigen::Vector2d& x_world) {
  DC_THROW_UNLESS(enclosure.map().dim() == 2 && radius >= 0 && x_world.allFinite());
  const Eigen::Vector2d x_model = normalization.ToModel(Eigen::VectorXd(x_world));
  const PointBound b = enclosure.EnclosePoint(x_model, NormalizationRoundingBound(normalization, x_world));
  Membership m;
  m.distance = (b.value - center).norm();
  // |v - c| in double: a subtraction per coordinate, two squares, a sum, a root.
  m.upper = RoundUp(m.distance, 6) + b.error;
  m.upper = RoundUp(m.upper, 1);
  m.lower = RoundDown(RoundDown(m.distance, 6) - b.error, 1);
  m.status = m.upper < radius   ? Membership::Status::kInside
             : m.lower > radius ? Membership::Status::kOutside
                                : Membership::Status::kUndecided;
  return m;
}

}  // namespace diffeocert::verify
