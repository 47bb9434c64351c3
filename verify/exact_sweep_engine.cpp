// RunExactSweep: every edge restricted exactly to the linear pieces of g.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <stdexcept>

#include <diffeocert/src/error.h>
#include <diffeocert/verify/clearance_engines.h>
#include <diffeocert/verify/rounding.h>

namespace diffeocert::verify {

void ClearanceBounds::Add(const SegmentPiece& p, int e, const Eigen::Vector2d& center) {
  if (p.cut()) {  // only a lower bound: the sweep stopped following the piece
    lower = std::min(lower, p.cut_lower);
    return;
  }
  const DistanceBounds d = AffineSegmentDistance(p.c, p.l, p.h, center);
  lower = std::min(lower, RoundDown(std::max(0.0, d.lower - p.error), 2));
  const double up = RoundUp(d.upper + p.error, 2);
  max_error = std::max(max_error, p.error);
  if (up < upper) {
    upper = up;
    edge = e;
    t = std::clamp(p.t_mid + d.argmin, 0.0, 1.0);
    piece_lo = std::max(0.0, p.t_mid - p.h);
    piece_hi = std::min(1.0, p.t_mid + p.h);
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
    piece_lo = o.piece_lo;
    piece_hi = o.piece_hi;
  }
}

bool ExactSweepOptions::IsValid(std::string* error) const {
  if (!(max_refined_pieces >= 0)) return Invalid(error, "ExactSweepOptions::max_refined_pieces must be >= 0");
  if (!(chunks >= 1)) return Invalid(error, "ExactSweepOptions::chunks must be >= 1");
  if (!(cutoff_samples >= 1)) return Invalid(error, "ExactSweepOptions::cutoff_samples must be >= 1");
  if (anchor_model && !anchor_model->allFinite())
    return Invalid(error, "ExactSweepOptions::anchor_model must be finite");
  return true;
}

namespace {

// The least |g(x) - center| over `count` points spread over all edges by arc
// length, in double (a threshold for the cutoff, not a bound); infinity when
// no point gives a finite value.
double SampledDistance(const DiffeoMap& map, const std::vector<ModelSegment>& edges, const Eigen::Vector2d& center,
                       int count) {
  double perimeter = 0;
  for (const auto& e : edges) perimeter += (e.b - e.a).norm();
  if (!(perimeter > 0) || !std::isfinite(perimeter) || count < 1) return std::numeric_limits<double>::infinity();
  PointBatch x(2, count);
  Eigen::Index n = 0;
  double start = 0;
  const double step = perimeter / count;
  for (const auto& e : edges) {
    const double len = (e.b - e.a).norm();
    for (; n < count; ++n) {
      const double s = (static_cast<double>(n) + 0.5) * step;
      if (s >= start + len && &e != &edges.back()) break;
      x.col(n) = e.a + std::clamp(len > 0 ? (s - start) / len : 0.0, 0.0, 1.0) * (e.b - e.a);
    }
    start += len;
  }
  PointBatch y;
  map.Evaluate(x.leftCols(n), &y);
  double best = std::numeric_limits<double>::infinity();
  for (Eigen::Index k = 0; k < n; ++k) {
    const double v = (y.col(k) - center).norm();
    if (std::isfinite(v)) best = std::min(best, v);
  }
  return best;
}

// The pass-1 cutoff (ExactSweepOptions::cutoff), the same for every shard:
// samples and anchor do not depend on it.
std::optional<SweepCutoff> MakePass1Cutoff(const MapEnclosure& enclosure, const std::vector<ModelSegment>& edges,
                                           const Eigen::Vector2d& center, const ExactSweepOptions& options) {
  if (!options.cutoff) return std::nullopt;
  const double sampled = SampledDistance(enclosure.map(), edges, center, options.cutoff_samples);
  if (!std::isfinite(sampled)) return std::nullopt;
  const Eigen::Vector2d anchor = options.anchor_model
                                     ? *options.anchor_model
                                     : Eigen::Vector2d(enclosure.map().Inverse(PointBatch(center)).col(0));
  if (!anchor.allFinite()) return std::nullopt;
  std::optional<SweepCutoff> cut = enclosure.MakeCutoff(anchor, center, sampled * (1 + 1e-4));
  if (cut && !(std::isfinite(cut->delta) && cut->delta < sampled)) return std::nullopt;  // an anchor far off
  return cut;
}

}  // namespace

ExactSweepPart RunExactSweepPart(const MapEnclosure& enclosure, const std::vector<ModelSegment>& edges,
                                 const Eigen::Vector2d& center, const ExactSweepOptions& options,
                                 const EdgeShard& shard) {
  ThrowUnlessValid(options);
  ThrowUnlessValid(shard);
  DC_THROW_UNLESS(enclosure.exact_pieces());
  ExactSweepPart part;
  part.shard = shard;
  // Edges are independent; long edges are cut into chunks for load balance
  // (by the whole perimeter, so that every split sees the same pieces), and
  // each job sweeps up to kChunksPerJob consecutive chunks of one edge in one
  // batch: the same pieces, in wider products (at the first layers a chunk
  // is one or two pieces, and a product of two columns is mostly packing).
  constexpr int kChunksPerJob = 4;
  struct Job {
    int edge;
    std::vector<std::pair<double, double>> intervals;
  };
  std::vector<Job> jobs;
  double perimeter = 0;
  for (const auto& e : edges) perimeter += (e.b - e.a).norm();
  for (int i = 0; i < static_cast<int>(edges.size()); ++i) {
    if (!shard.Contains(i)) continue;
    const double len = (edges[i].b - edges[i].a).norm();
    // Lengths that overflow (coordinates beyond ~1e154) give inf / inf = NaN,
    // which no int holds: such an edge is one chunk (finite counts, at most
    // chunks + 1 with rounding, are as before).
    const double want = perimeter > 0 ? std::ceil(options.chunks * len / perimeter) : 1;
    const int chunks = std::isfinite(want) ? std::max(1, static_cast<int>(std::min(want, options.chunks + 1.0))) : 1;
    for (int c = 0; c < chunks; ++c) {
      if (c % kChunksPerJob == 0) jobs.push_back({i, {}});
      jobs.back().intervals.emplace_back(static_cast<double>(c) / chunks,
                                         c + 1 == chunks ? 1.0 : static_cast<double>(c + 1) / chunks);
    }
  }
  enclosure.Prepare();  // with both threads, before the loop's tasks need it
  const std::optional<SweepCutoff> cutoff = MakePass1Cutoff(enclosure, edges, center, options);
  SweepOptions pass1_options;
  if (cutoff) pass1_options.cutoff = &*cutoff;
  // Pass 1: every piece; errors carried through the layers' structural nu_k.
  struct PieceBound {
    int edge;
    double t_lo, t_hi, lower;
    bool cut;
  };
  std::vector<std::vector<PieceBound>> per_job(jobs.size());
  std::vector<ClearanceBounds> job_bounds(jobs.size());
  std::vector<SweepStats> job_stats(jobs.size());
  std::vector<int64_t> job_pieces(jobs.size());
  std::mutex progress_mutex;  // the progress display only: results do not depend on it
  int64_t chunks_done = 0;
  double upper_so_far = std::numeric_limits<double>::infinity();
  tbb::parallel_for(size_t{0}, jobs.size(), [&](size_t j) {
    const auto pieces =
        enclosure.EncloseSegmentIntervals(edges[jobs[j].edge], jobs[j].intervals, pass1_options, &job_stats[j]);
    for (const auto& p : pieces) {
      ClearanceBounds one;
      one.Add(p, jobs[j].edge, center);
      job_bounds[j].Merge(one);
      per_job[j].push_back(
          {jobs[j].edge, std::max(0.0, p.t_mid - p.h), std::min(1.0, p.t_mid + p.h), one.lower, p.cut()});
    }
    job_pieces[j] = static_cast<int64_t>(pieces.size()) - job_stats[j].cut_pieces;
    if (options.progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      upper_so_far = std::min(upper_so_far, job_bounds[j].upper);
      options.progress(
          {"exact sweep (edge chunks)", ++chunks_done, static_cast<int64_t>(jobs.size()), NAN, upper_so_far});
    }
  });
  part.edge_lower.assign(static_cast<size_t>(shard.ItemsOf(static_cast<long long>(edges.size()))),
                         std::numeric_limits<double>::infinity());
  for (size_t j = 0; j < jobs.size(); ++j) {  // in job order: deterministic
    for (const PieceBound& p : per_job[j]) {
      double& lower = part.edge_lower[static_cast<size_t>(shard.PositionOf(p.edge))];
      lower = std::min(lower, p.lower);
    }
    part.pass1.Merge(job_bounds[j]);
    part.pieces += job_pieces[j];
    part.splits += job_stats[j].splits;
    part.relaxed_units += job_stats[j].relaxed_units;
    part.cut_pieces += job_stats[j].cut_pieces;
  }
  if (!options.refine) return part;
  // Pass 2: the pieces that could hold the shard's minimum (pass-1 lower bound
  // below its best upper bound) again, with Jacobian-product error bounds. A
  // cut piece's bound lies above the cutoff's threshold, above the minimum:
  // never a candidate (a shard whose pieces were all cut has no upper bound).
  std::vector<PieceBound> candidates;
  for (const auto& job : per_job)
    for (const auto& p : job) {
      if (p.lower < part.pass1.upper && !p.cut)
        candidates.push_back(p);
      else
        part.others_lower = std::min(part.others_lower, p.lower);
    }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const PieceBound& a, const PieceBound& b) { return a.lower < b.lower; });
  const size_t cap = static_cast<size_t>(options.max_refined_pieces);
  // A single run knows it will not refine more than the cap (the pass-1
  // bounds stand); a shard refines its smallest `cap` pieces, which is all the
  // merge can need when the whole boundary's candidates fit the cap.
  const size_t refine = shard.whole() && candidates.size() > cap ? 0 : std::min(candidates.size(), cap);
  if (refine < candidates.size()) part.unrefined_lower = candidates[refine].lower;
  SweepOptions precise;
  precise.jacobian_products = true;
  precise.accurate_products = true;
  part.refined.resize(refine);
  tbb::parallel_for(size_t{0}, refine, [&](size_t i) {
    const PieceBound& c = candidates[i];
    SweepStats stats;
    ExactSweepPart::RefinedPiece& r = part.refined[i];
    r.pass1_lower = c.lower;
    for (const auto& p : enclosure.EncloseSegment(edges[c.edge], c.t_lo, c.t_hi, precise, &stats))
      r.bounds.Add(p, c.edge, center);
    r.stable_layers = stats.stable_layers;
    r.unstable_layers = stats.unstable_layers;
  });
  return part;
}

ClearanceBounds MergeExactSweep(const std::vector<ExactSweepPart>& parts, const ExactSweepOptions& options,
                                ExactSweepDetails* details) {
  ThrowUnlessValid(options);
  DC_THROW_UNLESS(details != nullptr && !parts.empty());
  ClearanceBounds best;
  for (const ExactSweepPart& p : parts) {
    best.Merge(p.pass1);
    details->pieces += p.pieces;
    details->splits += p.splits;
    details->relaxed_units += p.relaxed_units;
    details->cut_pieces += p.cut_pieces;
  }
  if (!options.refine) return best;
  // The pieces a single run re-bounds: pass-1 lower bound below the best upper
  // bound over all shards. Every other piece keeps its pass-1 lower bound,
  // already >= the upper bound.
  double others = std::numeric_limits<double>::infinity();
  bool beyond_cap = false;
  std::vector<const ExactSweepPart::RefinedPiece*> candidates;
  for (const ExactSweepPart& p : parts) {
    others = std::min(others, p.others_lower);
    if (p.unrefined_lower < best.upper)
      beyond_cap = true;  // the shard's cap alone is exceeded
    else
      others = std::min(others, p.unrefined_lower);
    for (const auto& r : p.refined) {
      if (r.pass1_lower < best.upper)
        candidates.push_back(&r);
      else
        others = std::min(others, r.pass1_lower);
    }
  }
  if (beyond_cap || candidates.empty() || candidates.size() > static_cast<size_t>(options.max_refined_pieces))
    return best;
  ClearanceBounds refined;
  for (const auto* r : candidates) {
    refined.Merge(r->bounds);
    details->stable_layers += r->stable_layers;
    details->unstable_layers += r->unstable_layers;
  }
  details->refined_pieces = static_cast<int64_t>(candidates.size());
  if (refined.upper < best.upper) {
    best.upper = refined.upper;
    best.edge = refined.edge;
    best.t = refined.t;
    best.piece_lo = refined.piece_lo;
    best.piece_hi = refined.piece_hi;
  }
  best.lower = std::min(others, refined.lower);
  best.max_error = refined.max_error;
  return best;
}

ClearanceBounds RunExactSweep(const MapEnclosure& enclosure, const std::vector<ModelSegment>& edges,
                              const Eigen::Vector2d& center, const ExactSweepOptions& options,
                              ExactSweepDetails* details) {
  DC_THROW_UNLESS(details != nullptr);
  return MergeExactSweep({RunExactSweepPart(enclosure, edges, center, options, EdgeShard{})}, options, details);
}

}  // namespace diffeocert::verify
