// The safety gate: combines the boundary clearance (S1/S2), the centre's
// preimage check and the data check (S10) into one verdict for a radius.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/labelled_data.h>
#include <diffeocert/src/map.h>
#include <diffeocert/src/normalization.h>
#include <diffeocert/verify/boundary_clearance.h>
#include <diffeocert/verify/coverage.h>
#include <diffeocert/verify/data_check.h>
#include <diffeocert/verify/gradient_flow.h>
#include <diffeocert/verify/local_constants.h>
#include <diffeocert/verify/moving_goal.h>
#include <diffeocert/verify/progress.h>
#include <diffeocert/verify/sphere_world_certificate.h>

namespace diffeocert::verify {

enum class Verdict { kCertified, kViolated, kInconclusive };
const char* VerdictName(Verdict v);  // "certified", "violated", "inconclusive"
int ExitCodeFor(Verdict v);          // 0, 1, 2

// Optional limits on the proved constants that join the verdict: certified
// when the proved bound meets the limit, violated when the attained value (a
// witness) breaks it, inconclusive in between (or without local constants).
struct LocalConstantGates {
  std::optional<double> max_velocity_world;  // sup |f| over X' x X', world units per second, at lambda
  std::optional<double> max_kappa;           // M_hull / m
  std::optional<double> min_sigma;           // m = min sigma_min(G) over X'
  bool any() const { return max_velocity_world || max_kappa || min_sigma; }
};

struct GateResult {
  std::string name;  // "max_velocity", "max_kappa", "min_sigma"
  double limit = 0;
  Verdict status = Verdict::kInconclusive;
  double proved = 0;    // the proved bound compared with the limit
  double attained = 0;  // the witness value
  std::string explanation;
};

struct CertifyRequest {
  const DiffeoMap* map = nullptr;
  const geometry::SafeSet* safe_set = nullptr;
  Normalization normalization;
  // Exactly one of: the centre in z-space, or a world point whose image is the centre.
  std::optional<Eigen::Vector2d> center;
  std::optional<Eigen::Vector2d> center_point_world;
  std::optional<double> radius;  // empty: certify the largest radius (open ball of radius r_lo)
  ClearanceOptions clearance;
  bool measure_coverage = true;  // area(X') / area(X_safe)
  CoverageOptions coverage;
  const LabelledData* data = nullptr;  // S10, optional
  // S3-S6 (and S8's bounds) proved over X' when the clearance is certified
  // (verify/local_constants.h); the gates below make them part of the verdict.
  bool certify_local_constants = true;
  LocalConstantsOptions local_constants;
  LocalConstantGates gates;
  // S9: gradient flow against natural gradient flow on the boundary of X'
  // (verify/gradient_flow.h; ~1,000 batched boundary points plus a 1-D search).
  bool compare_gradient_flows = true;
  GradientFlowOptions gradient_flow;
  // S7: with a goal-speed bound b (world units/s), the moving-goal tracking bound.
  std::optional<MovingGoalOptions> moving_goal;
  // Optional: each stage's start, and the clearance engine's steps.
  ProgressCallback progress;
  // A sphere world (docs/sphere-worlds.md): the holes with a disk map inside
  // it, the clearance runs over the other rings only. Empty: today's certificate.
  std::optional<SphereWorldRequest> sphere_world;
};

struct Certificate {
  Verdict verdict = Verdict::kInconclusive;
  double radius = 0;  // the radius the verdict is about
  bool radius_is_max = false;
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  // z-space, the exact double vector certified
  std::optional<Eigen::Vector2d> center_point_world;
  Verdict clearance_status = Verdict::kInconclusive;
  ClearanceResult clearance;
  Verdict center_status = Verdict::kInconclusive;
  CenterCheck center_check;
  std::optional<CoverageResult> coverage;  // of the certified radius, when certified
  std::optional<DataCheckResult> data;
  std::optional<LocalConstantsResult> local_constants;
  Verdict data_status = Verdict::kInconclusive;
  std::vector<GateResult> gates;  // one per requested gate, in the order max_velocity, max_kappa, min_sigma
  std::optional<GradientFlowResult> gradient_flow;  // S9, when certified
  std::optional<MovingGoalResult> moving_goal;      // S7, when certified and a goal-speed bound is given
  std::string explanation;                          // one sentence a person can read
  // Conditions (2) and (3) of the sphere world, when one was requested; the
  // clearance above is then over the rings assigned to the exterior only, and
  // the coverage and the planner's straight-line statements (S7, S9) are not
  // measured (they are about g^{-1}(B)).
  std::optional<SphereWorldResult> sphere_world;
};

Certificate Certify(const CertifyRequest& request);
// The ball's centre: request.center, or g at request.center_point_world.
Eigen::Vector2d CenterOf(const CertifyRequest& request);
// request.clearance, with the centre point (model coordinates) as the exact
// sweep's anchor when the centre is its image (ExactSweepOptions::anchor_model).
ClearanceOptions ClearanceOptionsOf(const CertifyRequest& request);

// The verdict from the gate's two proofs, then the checks that need the
// certified radius (data, coverage, local bounds). Certify's second half, also
// used to finish merged shards (verify/certificate_parts.h): `enclosure`,
// request.map and request.safe_set may be null when nothing needs them.
Certificate Conclude(const CertifyRequest& request, const MapEnclosure* enclosure, const Eigen::Vector2d& center,
                     ClearanceResult clearance, CenterCheck center_check,
                     std::optional<SphereWorldResult> sphere_world = std::nullopt);

// The gates' verdicts from the proved constants (`constants` null: inconclusive).
void EvaluateGates(const LocalConstantGates& gates, const LocalConstantsResult* constants,
                   std::vector<GateResult>* out);

}  // namespace diffeocert::verify
