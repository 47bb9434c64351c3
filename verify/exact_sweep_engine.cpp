// RunExactSweep: every edge restricted exactly to the linear pieces of g.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <stdexcept>

#include "src/error.h"
#include "verify/clearance_engines.h"
#include "verify/rounding.h"

namespace diffeocert::verify {

void ClearanceBounds::Add(const SegmentPiece& p, int e, const Eigen::Vector2d& center) {
  const DistanceBounds d = AffineSegmentDistance(p.c, p.l, p.h, center);
  lower = std::min(lower, RoundDown(std::max(0.0, d.lower - p.error), 2));
  const double up = RoundUp(d.upper + p.error, 2);
  max_error = std::max(max_error, p.error);
  if (up < upper) {
    upper = up;
    edge = e;
    t = std::clamp(p.t_mid + d.argmin, 0.0, 1.0);
  }
}

void ClearanceBounds::Merge(const ClearanceBounds& o) {
  lower = std::min(lower, o.lower);
  max_error = std::max(max_error, o.max_error);
  // Ties go to the smaller (edge, t) so that results do not depend on thread timing.
  if (o.upper < upper || (o.upper == upper && (o.edge < edge || (o.edge == edge && o.t < t)))) {
    upper = o.upper;
    edge = o.edge;
    t = o.t;
  }
}

void ExactSweepOptions::Validate() const {
  if (!(max_refined_pieces >= 0)) throw std::invalid_argument("ExactSweepOptions::max_refined_pieces must be >= 0");
  if (!(chunks >= 1)) throw std::invalid_argument("ExactSweepOptions::chunks must be >= 1");
}

ClearanceBounds RunExactSweep(const MapEnclosure& enclosure, const std::vector<ModelSegment>& edges,
                              const Eigen::Vector2d& center, const ExactSweepOptions& options,
                              ExactSweepDetails* details) {
  options.Validate();
  DC_THROW_UNLESS(enclosure.exact_pieces());
  DC_THROW_UNLESS(details != nullptr);
  // Edges are independent; long edges are cut into chunks for load balance.
  struct Job {
    int edge;
    double t_lo, t_hi;
  };
  std::vector<Job> jobs;
  double perimeter = 0;
  for (const auto& e : edges) perimeter += (e.b - e.a).norm();
  for (int i = 0; i < static_cast<int>(edges.size()); ++i) {
    const double len = (edges[i].b - edges[i].a).norm();
    const int chunks =
        perimeter > 0 ? std::max(1, static_cast<int>(std::ceil(options.chunks * len / perimeter))) : 1;
    for (int c = 0; c < chunks; ++c)
      jobs.push_back({i, static_cast<double>(c) / chunks, c + 1 == chunks ? 1.0 : static_cast<double>(c + 1) / chunks});
  }
  // Pass 1: every piece; errors carried through the layers' structural nu_k.
  struct PieceBound {
    int edge;
    double t_lo, t_hi, lower;
  };
  std::vector<std::vector<PieceBound>> per_job(jobs.size());
  std::vector<ClearanceBounds> job_bounds(jobs.size());
  std::vector<SweepStats> job_stats(jobs.size());
  std::vector<int64_t> job_pieces(jobs.size());
  tbb::parallel_for(size_t{0}, jobs.size(), [&](size_t j) {
    const auto pieces = enclosure.EncloseSegment(edges[jobs[j].edge], jobs[j].t_lo, jobs[j].t_hi, {}, &job_stats[j]);
    for (const auto& p : pieces) {
      ClearanceBounds one;
      one.Add(p, jobs[j].edge, center);
      job_bounds[j].Merge(one);
      per_job[j].push_back({jobs[j].edge, std::max(0.0, p.t_mid - p.h), std::min(1.0, p.t_mid + p.h), one.lower});
    }
    job_pieces[j] = static_cast<int64_t>(pieces.size());
  });
  ClearanceBounds best;
  for (size_t j = 0; j < jobs.size(); ++j) {  // in job order: deterministic
    best.Merge(job_bounds[j]);
    details->pieces += job_pieces[j];
    details->splits += job_stats[j].splits;
    details->relaxed_units += job_stats[j].relaxed_units;
  }
  if (!options.refine) return best;
  // Pass 2: the pieces that could hold the minimum (pass-1 lower bound below
  // the best upper bound) again, with Jacobian-product error bounds. Every
  // other piece keeps its pass-1 lower bound, already >= the upper bound.
  std::vector<PieceBound> candidates;
  double others = std::numeric_limits<double>::infinity();
  for (const auto& job : per_job)
    for (const auto& p : job) {
      if (p.lower < best.upper) candidates.push_back(p);
      else others = std::min(others, p.lower);
    }
  if (candidates.empty() || candidates.size() > static_cast<size_t>(options.max_refined_pieces)) return best;
  SweepOptions precise;
  precise.jacobian_products = true;
  precise.accurate_products = true;
  std::vector<ClearanceBounds> refined_parts(candidates.size());
  std::vector<SweepStats> refined_stats(candidates.size());
  tbb::parallel_for(size_t{0}, candidates.size(), [&](size_t i) {
    const PieceBound& c = candidates[i];
    for (const auto& p : enclosure.EncloseSegment(edges[c.edge], c.t_lo, c.t_hi, precise, &refined_stats[i]))
      refined_parts[i].Add(p, c.edge, center);
  });
  ClearanceBounds refined;
  for (size_t i = 0; i < candidates.size(); ++i) {
    refined.Merge(refined_parts[i]);
    details->stable_layers += refined_stats[i].stable_layers;
    details->unstable_layers += refined_stats[i].unstable_layers;
  }
  details->refined_pieces = static_cast<int64_t>(candidates.size());
  if (refined.upper < best.upper) {
    best.upper = refined.upper;
    best.edge = refined.edge;
    best.t = refined.t;
  }
  best.lower = std::min(others, refined.lower);
  best.max_error = refined.max_error;
  return best;
}

}  // namespace diffeocert::verify
