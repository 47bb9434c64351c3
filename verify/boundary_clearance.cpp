#include "verify/boundary_clearance.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "src/error.h"
#include "verify/rounding.h"

namespace diffeocert::verify {

namespace {

constexpr double u = kUnitRoundoff;

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

void ClearanceOptions::Validate() const {
  exact.Validate();
  branch_and_bound.Validate();
  if (!(search.global_evaluations >= 0 && search.starts >= 0 && search.samples_per_edge >= 2))
    throw std::invalid_argument(
        "ClearanceOptions::search: global_evaluations and starts must be >= 0, samples_per_edge >= 2");
}

std::string ClearanceResult::WorstCaseDescription() const {
  std::string s = SourceName(worst_case_by);
  if (worst_case_confirmed) s += std::string(" (confirmed by ") + MethodName(method) + ")";
  return s;
}

PointBound SoundPointValue(const DiffeoMap& map, const Eigen::Vector2d& x, double input_error,
                           const WeightErrorBounds* weights) {
  if (const auto* net = dynamic_cast<const BiLipNet*>(&map))
    return ReluBiLipNetEnclosure(*net, weights).EnclosePoint(x, input_error);
  return MapEnclosure::For(map)->EnclosePoint(x, input_error);
}

ClearanceResult BoundaryClearance(const DiffeoMap& map, const geometry::SafeSet& safe_set,
                                  const Normalization& normalization, const Eigen::Vector2d& center,
                                  const ClearanceOptions& options) {
  return BoundaryClearance(*MapEnclosure::For(map), safe_set, normalization, center, options);
}

ClearanceResult BoundaryClearance(const MapEnclosure& enclosure, const geometry::SafeSet& safe_set,
                                  const Normalization& normalization, const Eigen::Vector2d& center,
                                  const ClearanceOptions& options) {
  options.Validate();
  const DiffeoMap& map = enclosure.map();
  DC_THROW_UNLESS(map.dim() == 2);
  const auto start = std::chrono::steady_clock::now();
  const std::vector<geometry::BoundaryEdge> edges = safe_set.BoundaryEdges();
  std::vector<ModelSegment> model_edges;
  model_edges.reserve(edges.size());
  for (const auto& e : edges) model_edges.push_back(ToModelSegment(e, normalization));

  ClearanceResult r;
  r.edges = static_cast<int64_t>(edges.size());
  ClearanceMethod method = options.method;
  if (method == ClearanceMethod::kAuto)
    method = enclosure.exact_pieces() ? ClearanceMethod::kExact : ClearanceMethod::kBranchAndBound;
  if (method == ClearanceMethod::kExact && !enclosure.exact_pieces())
    ThrowUsageError("--method exact needs a piecewise-affine (relu) map; '" + map.kind() +
                    "' is smooth: use branch-and-bound");
  r.method = method;

  if ((options.run_search || method == ClearanceMethod::kSearch) && options.progress)
    options.progress({"worst-case search", 0, 0, NAN, NAN});
  if (options.run_search || method == ClearanceMethod::kSearch) {
    r.search = SearchBoundaryMinimum(map, edges, normalization, center, options.search);
    r.evaluations += r.search->evaluations;
  }
  ClearanceBounds best;
  switch (method) {
    case ClearanceMethod::kSearch: {
      // A double evaluation's value is not a bound: report its rigorous upper bound.
      const auto& s = *r.search;
      const ModelSegment& e = model_edges[s.edge];
      const PointBound v = enclosure.EnclosePoint(e.a + s.t * (e.b - e.a), e.input_error);
      best.upper = RoundUp((v.value - center).norm() + v.error, 4);
      best.lower = 0;
      best.edge = s.edge;
      best.t = s.t;
      r.proved = false;
      break;
    }
    case ClearanceMethod::kExact:
    {
      ExactSweepOptions exact = options.exact;
      if (!exact.progress) exact.progress = options.progress;
      best = RunExactSweep(enclosure, model_edges, center, exact, &r.exact_sweep.emplace());
    }
      r.proved = true;
      r.gap_closed = true;
      break;
    case ClearanceMethod::kBranchAndBound:
    {
      BranchAndBoundOptions bnb = options.branch_and_bound;
      if (!bnb.progress) bnb.progress = options.progress;
      best = RunBranchAndBound(enclosure, model_edges, center, bnb, &r.branch_and_bound.emplace());
    }
      // Every box's lower bound is sound, even when the budget stopped the refinement.
      r.proved = true;
      r.gap_closed = r.branch_and_bound->gap_closed;
      break;
    case ClearanceMethod::kAuto:
      ThrowInternal("unresolved clearance method");
  }

  r.lower_bound = std::max(0.0, best.lower);
  r.upper_bound = best.upper;
  r.max_piece_error = best.max_error;
  const ModelSegment& we = model_edges[best.edge];
  r.witness.edge = best.edge;
  r.witness.t = best.t;
  r.witness.x_world = edges[best.edge].a + best.t * (edges[best.edge].b - edges[best.edge].a);
  r.witness.x_model = we.a + best.t * (we.b - we.a);
  r.witness.value = (map.Evaluate(Eigen::VectorXd(r.witness.x_model)) - center).norm();
  if (method == ClearanceMethod::kSearch) {
    r.worst_case_by = r.search->found_by;
  } else {
    r.worst_case_by = method == ClearanceMethod::kExact ? WorstCaseSource::kExactSweep
                                                        : WorstCaseSource::kBranchAndBound;
    // If the search found the same worst case (to 1e-9) before the proof, credit it.
    if (r.search && r.search->value <= r.witness.value * (1 + 1e-9)) {
      r.worst_case_by = r.search->found_by;
      r.worst_case_confirmed = true;
    }
  }
  r.seconds = Seconds(start);
  return r;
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
                                   normalization.offset.cwiseAbs()).norm();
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
