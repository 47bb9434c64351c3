#include <diffeocert/verify/boundary_clearance.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <diffeocert/src/error.h>
#include <diffeocert/verify/clearance_engine.h>
#include <diffeocert/verify/rounding.h>

namespace diffeocert::verify {

namespace {

constexpr double u = kUnitRoundoff;

}  // namespace

bool ClearanceOptions::IsValid(std::string* error) const {
  if (!exact.IsValid(error)) return false;
  if (!branch_and_bound.IsValid(error)) return false;
  if (!(search.global_evaluations >= 0 && search.starts >= 0 && search.samples_per_edge >= 2))
    return Invalid(error,
                   "ClearanceOptions::search: global_evaluations and starts must be >= 0, samples_per_edge >= 2");
  if (!(search.cross_check_min_samples >= 1 && search.cross_check_samples_per_edge >= 0 &&
        search.cross_check_piece_points >= 0 && search.cross_check_iterations >= 0))
    return Invalid(error,
                   "ClearanceOptions::search: cross_check_min_samples must be >= 1, the other cross-check counts >= 0");
  return true;
}

std::string ClearanceResult::WorstCaseDescription() const {
  std::string s = SourceName(worst_case_by);
  if (worst_case_confirmed)
    s += std::string(" (confirmed by ") + MethodName(method) + ")";
  else if (search && search->role == SearchRole::kCrossCheck)
    s += " (cross-checked by sampling)";
  return s;
}

PointBound SoundPointValue(const DiffeoMap& map, const Eigen::Vector2d& x, double input_error,
                           const WeightErrorBounds* weights) {
  return MapEnclosure::For(map, weights)->EnclosePoint(x, input_error);
}

ClearanceResult BoundaryClearance(const DiffeoMap& map, const geometry::SafeSet& safe_set,
                                  const Normalization& normalization, const Eigen::Vector2d& center,
                                  const ClearanceOptions& options) {
  return BoundaryClearance(*MapEnclosure::For(map), safe_set, normalization, center, options);
}

ClearanceResult BoundaryClearance(const MapEnclosure& enclosure, const geometry::SafeSet& safe_set,
                                  const Normalization& normalization, const Eigen::Vector2d& center,
                                  const ClearanceOptions& options) {
  ThrowUnlessValid(options);
  DC_THROW_UNLESS(enclosure.map().dim() == 2);
  // The registry's engine for the method (verify/clearance_engine.h); it refuses a map it cannot handle.
  const std::unique_ptr<ClearanceEngine> engine = ChooseClearanceEngine(options.method, enclosure);
  return engine->Run({enclosure, safe_set, normalization, center}, options);
}

CenterCheck CheckCenterPreimage(const MapEnclosure& enclosure, const geometry::SafeSet& safe_set,
                                const Normalization& normalization, const Eigen::Vector2d& center,
                                const std::optional<Eigen::Vector2d>& center_point_world) {
  CenterCheck out;
  const DiffeoMap& map = enclosure.map();
  if (center_point_world) {
    out.preimage_model = normalization.ToModel(Eigen::VectorXd(*center_point_world));
  } else {
    out.preimage_model = map.Inverse(PointBatch(center)).col(0);
  }
  const double x_err = Gamma(2) * (normalization.scale.cwiseAbs().cwiseProduct(out.preimage_model.cwiseAbs()) +
                                   normalization.offset.cwiseAbs())
                                      .norm();
  const double radius_model = enclosure.PreimageRadius(out.preimage_model, center);
  out.preimage_world = normalization.ToWorld(Eigen::VectorXd(out.preimage_model));
  const double min_scale = normalization.scale.cwiseAbs().minCoeff();
  out.radius_world = RoundUp((radius_model + x_err) / min_scale + 4 * u * out.preimage_world.norm(), 4);
  // An overflow on the way (a centre such as (1e300, 0)) decides nothing.
  if (!out.preimage_world.allFinite() || !std::isfinite(out.radius_world)) {
    out.detail = "preimage of the centre could not be enclosed (not a finite number; overflow?)";
    return out;
  }
  if (safe_set.DiskInInterior(out.preimage_world, out.radius_world)) {
    out.status = CenterCheck::Status::kInside;
    out.detail = "preimage of the centre lies in the interior of the safe set";
  } else if (safe_set.Locate(out.preimage_world) != geometry::Location::kInside &&
             safe_set.DistanceToBoundary(out.preimage_world) > 2 * out.radius_world) {
    out.status = CenterCheck::Status::kOutside;
    out.detail = "preimage of the centre lies outside the safe set (or in a hole)";
  } else {
    out.detail = "preimage of the centre is within rounding of the boundary";
  }
  return out;
}

}  // namespace diffeocert::verify
