// The safety gate: combines the boundary clearance (S1/S2), the centre's
// preimage check and the data check (S10) into one verdict for a radius.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "geometry/safe_set.h"
#include "src/map.h"
#include "src/normalization.h"
#include "src/labelled_data.h"
#include "verify/boundary_clearance.h"
#include "verify/coverage.h"
#include "verify/data_check.h"
#include "verify/local_bounds.h"

namespace diffeocert::verify {

enum class Verdict { kCertified, kViolated, kInconclusive };
const char* VerdictName(Verdict v);  // "certified", "violated", "inconclusive"
int ExitCodeFor(Verdict v);          // 0, 1, 2

struct CertifyRequest {
  const DiffeoMap* map = nullptr;
  const geometry::SafeSet* safe_set = nullptr;
  Normalization normalization;
  // Exactly one of: the centre in z-space, or a world point whose image is the centre.
  std::optional<Eigen::Vector2d> center;
  std::optional<Eigen::Vector2d> center_point_world;
  std::optional<double> radius;  // empty: certify the largest radius (open ball of radius r_lo)
  ClearanceOptions clearance;
  bool measure_coverage = true;       // area(X') / area(X_safe)
  CoverageOptions coverage;
  const LabelledData* data = nullptr;  // S10, optional
  bool measure_local_bounds = true;    // S3-S6 on samples of X' (measured, not proved)
  LocalBoundsOptions local_bounds;
};

struct Certificate {
  Verdict verdict = Verdict::kInconclusive;
  double radius = 0;   // the radius the verdict is about
  bool radius_is_max = false;
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  // z-space, the exact double vector certified
  std::optional<Eigen::Vector2d> center_point_world;
  Verdict clearance_status = Verdict::kInconclusive;
  ClearanceResult clearance;
  Verdict center_status = Verdict::kInconclusive;
  CenterCheck center_check;
  std::optional<CoverageResult> coverage;  // of the certified radius, when certified
  std::optional<DataCheckResult> data;
  std::optional<LocalBoundsResult> local_bounds;
  double local_bounds_lambda = 1.0;
  Verdict data_status = Verdict::kInconclusive;
  std::string explanation;  // one sentence a person can read
};

Certificate Certify(const CertifyRequest& request);
// The ball's centre: request.center, or g at request.center_point_world.
Eigen::Vector2d CenterOf(const CertifyRequest& request);

// The verdict from the gate's two proofs, then the checks that need the
// certified radius (data, coverage, local bounds). Certify's second half, also
// used to finish merged shards (verify/certificate_parts.h): `enclosure`,
// request.map and request.safe_set may be null when nothing needs them.
Certificate Conclude(const CertifyRequest& request, const MapEnclosure* enclosure, const Eigen::Vector2d& center,
                     ClearanceResult clearance, CenterCheck center_check);

}  // namespace diffeocert::verify
