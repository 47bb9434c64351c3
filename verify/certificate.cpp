#include "verify/certificate.h"

#include <sstream>

#include "src/error.h"

namespace diffeocert::verify {

const char* VerdictName(Verdict v) {
  switch (v) {
    case Verdict::kCertified: return "certified";
    case Verdict::kViolated: return "violated";
    case Verdict::kInconclusive: return "inconclusive";
  }
  return "?";
}

int ExitCodeFor(Verdict v) {
  return v == Verdict::kCertified ? 0 : v == Verdict::kViolated ? 1 : 2;
}

Certificate Certify(const CertifyRequest& q) {
  DC_THROW_UNLESS(q.map != nullptr && q.safe_set != nullptr);
  DC_THROW_UNLESS(q.center.has_value() != q.center_point_world.has_value());
  if (q.map->dim() != 2) ThrowUsageError("certify needs a planar map (dim 2), model has dim " + std::to_string(q.map->dim()));
  if (q.radius && !(*q.radius >= 0)) ThrowUsageError("--radius must be >= 0");
  Certificate c;
  c.center_point_world = q.center_point_world;
  c.center = q.center ? *q.center
                      : Eigen::Vector2d(q.map->Evaluate(q.normalization.ToModel(Eigen::VectorXd(*q.center_point_world))));
  // The effective weights' rounding bounds depend on the model only: once.
  auto stage = [&](const char* name) {
    if (q.progress) q.progress(ProgressUpdate{name, 0, 0, NAN, NAN});
  };
  stage("weight rounding bounds");
  const WeightErrorBounds weights = WeightBoundsFor(*q.map);
  ClearanceOptions clearance = q.clearance;
  if (!clearance.progress) clearance.progress = q.progress;
  c.clearance = BoundaryClearance(*q.map, *q.safe_set, q.normalization, c.center, clearance, &weights);
  stage("centre preimage");
  c.center_check = CheckCenterPreimage(*q.map, *q.safe_set, q.normalization, c.center, q.center_point_world, &weights);
  c.center_status = c.center_check.status == CenterCheck::Status::kInside    ? Verdict::kCertified
                    : c.center_check.status == CenterCheck::Status::kOutside ? Verdict::kViolated
                                                                            : Verdict::kInconclusive;
  const ClearanceResult& b = c.clearance;
  c.radius_is_max = !q.radius.has_value();
  c.radius = q.radius ? *q.radius : b.lower_bound;
  std::ostringstream why;
  if (c.radius_is_max) {
    // The open ball of radius r_lo: boundary points have |g - c| >= r_lo.
    c.clearance_status = (b.proved && b.lower_bound > 0) ? Verdict::kCertified : Verdict::kInconclusive;
    if (b.proved && b.lower_bound > 0) why << "every boundary point maps at distance >= " << b.lower_bound;
    else why << "no positive radius proved (lower bound " << b.lower_bound << ")";
  } else if (b.proved && c.radius < b.lower_bound) {
    c.clearance_status = Verdict::kCertified;
    why << "every boundary point maps at distance >= " << b.lower_bound << " > r = " << c.radius;
  } else if (c.radius >= b.upper_bound) {
    c.clearance_status = Verdict::kViolated;
    why << "boundary point (" << b.witness.x_world.x() << ", " << b.witness.x_world.y()
        << ") maps at distance <= " << b.upper_bound << " <= r = " << c.radius;
  } else {
    c.clearance_status = Verdict::kInconclusive;
    why << "r = " << c.radius << " lies between the bounds [" << b.lower_bound << ", " << b.upper_bound << "]";
  }
  if (c.center_status == Verdict::kViolated) {
    c.verdict = Verdict::kViolated;
    why << "; " << c.center_check.detail;
  } else if (c.clearance_status == Verdict::kViolated) {
    c.verdict = Verdict::kViolated;
  } else if (c.clearance_status == Verdict::kCertified && c.center_status == Verdict::kCertified) {
    c.verdict = Verdict::kCertified;
  } else {
    c.verdict = Verdict::kInconclusive;
    if (c.center_status != Verdict::kCertified) why << "; " << c.center_check.detail;
  }
  if (q.data) {
    c.data = CheckData(*q.map, q.normalization, c.center, c.radius, *q.data, &weights);
    if (c.data->has_violation()) {
      c.data_status = Verdict::kViolated;
      c.verdict = Verdict::kViolated;
      why << "; " << c.data->unsafe_inside_proved << " unsafe data point(s) inside X'";
    } else {
      c.data_status = Verdict::kCertified;  // checked point by point; none inside
    }
  }
  if (q.measure_coverage && c.verdict == Verdict::kCertified && c.radius > 0) stage("coverage");
  if (q.measure_coverage && c.verdict == Verdict::kCertified && c.radius > 0)
    c.coverage = MeasureCoverage(*q.map, *q.safe_set, q.normalization, c.center, c.radius, q.coverage);
  if (q.measure_local_bounds && c.verdict == Verdict::kCertified && c.radius > 0) stage("local bounds");
  if (q.measure_local_bounds && c.verdict == Verdict::kCertified && c.radius > 0) {
    c.local_bounds_lambda = q.local_bounds.lambda;
    c.local_bounds = MeasureLocalBounds(*q.map, *q.safe_set, q.normalization, c.center, c.radius, q.local_bounds);
  }
  c.explanation = why.str();
  return c;
}

}  // namespace diffeocert::verify
