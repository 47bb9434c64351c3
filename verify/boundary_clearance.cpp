#include "verify/boundary_clearance.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <queue>

#include "src/bilipnet.h"
#include "src/error.h"
#include "src/shear_map.h"
#include "verify/relu_sweep.h"
#include "verify/rounding.h"
#include "verify/weight_error.h"

namespace diffeocert::verify {

const char* MethodName(ClearanceMethod m) {
  switch (m) {
    case ClearanceMethod::kAuto: return "auto";
    case ClearanceMethod::kExact: return "exact-relu-sweep";
    case ClearanceMethod::kBranchAndBound: return "branch-and-bound";
    case ClearanceMethod::kSearch: return "search";
  }
  return "?";
}

namespace {

constexpr double u = kUnitRoundoff;

// One edge in model coordinates, with the rounding of the normalisation.
struct ModelEdge {
  Eigen::Vector2d a, b;
  double input_error = 0;
};

ModelEdge ToModelEdge(const geometry::BoundaryEdge& e, const Normalization& n) {
  ModelEdge m;
  m.a = n.ToModel(Eigen::VectorXd(e.a));
  m.b = n.ToModel(Eigen::VectorXd(e.b));
  // x_model = scale * x + offset: two roundings per coordinate; the segment
  // between the rounded endpoints is within the larger endpoint error.
  auto err = [&](const Eigen::Vector2d& w) {
    return Gamma(2) * (n.scale.cwiseAbs().cwiseProduct(w.cwiseAbs()) + n.offset.cwiseAbs()).norm();
  };
  m.input_error = RoundUp(std::max(err(e.a), err(e.b)), 4);
  return m;
}

// Taylor enclosure of the shear map on x(t) = a + t d, |t - t_mid| <= h.
SegmentPiece ShearEnclosure(const ModelEdge& e, double t_mid, double h) {
  const Eigen::Vector2d d = e.b - e.a;
  const Eigen::Vector2d c = e.a + t_mid * d;
  const double c1 = c.x();
  const double r1 = h * std::abs(d.x());  // |x1 - c1| <= r1
  const double xmax = std::abs(c1) + r1;
  // |phi''| = |h''(x) x + 2 h'(x)| <= 27 |x| + 20 on the interval.
  const double M2 = 27.0 * xmax + 20.0;
  SegmentPiece p;
  p.t_mid = t_mid;
  p.h = h;
  p.c = Eigen::Vector2d(c1, ShearMap::Phi(c1) + c.y());
  p.l = Eigen::Vector2d(d.x(), ShearMap::PhiPrime(c1) * d.x() + d.y());
  // libm sin/cos are within 1 ulp; 16u per term covers them and the sums.
  const double phi_err = 16 * u * (3 * std::abs(c1) + 3 * c1 * c1 + std::abs(c.y()) + 1);
  const double dphi_err = 16 * u * (16 * std::abs(c1) + 6) * std::abs(d.x()) * h + 4 * u * std::abs(d.y()) * h;
  // Input rounding: |phi'| = |h' x + h| <= 10|x| + 3 + 3|x|, so g is (13 xmax + 5)-Lipschitz here.
  const double lip = 13 * xmax + 5;
  const double input = lip * (e.input_error + 2 * u * (e.a.norm() + std::abs(t_mid) * d.norm()) + u * d.norm() * h);
  p.error = RoundUp(0.5 * M2 * r1 * r1 + phi_err + dphi_err + input, 8);
  return p;
}

struct Bounds {
  double lower = std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  int edge = -1;
  double t = 0;
  double max_error = 0;
};

// Folds one enclosure piece into the running bounds.
void Accumulate(const SegmentPiece& p, int edge, const Eigen::Vector2d& center, Bounds* b) {
  const DistanceBounds d = AffineSegmentDistance(p.c, p.l, p.h, center);
  b->lower = std::min(b->lower, RoundDown(std::max(0.0, d.lower - p.error), 2));
  const double up = RoundUp(d.upper + p.error, 2);
  b->max_error = std::max(b->max_error, p.error);
  if (up < b->upper) {
    b->upper = up;
    b->edge = edge;
    b->t = std::clamp(p.t_mid + d.argmin, 0.0, 1.0);
  }
}

void Merge(const Bounds& from, Bounds* into) {
  into->lower = std::min(into->lower, from.lower);
  into->max_error = std::max(into->max_error, from.max_error);
  if (from.upper < into->upper) {
    into->upper = from.upper;
    into->edge = from.edge;
    into->t = from.t;
  }
}

// Enclosures of g on a sub-interval of an edge, for any supported map.
std::vector<SegmentPiece> Enclose(const DiffeoMap& map, const WeightErrorBounds* weights, const ModelEdge& e,
                                  double t_lo, double t_hi, SweepStats* stats) {
  if (const auto* net = dynamic_cast<const BiLipNet*>(&map))
    return SweepSegment(*net, *weights, e.a, e.b, t_lo, t_hi, e.input_error, {}, stats);
  if (dynamic_cast<const ShearMap*>(&map)) {
    const double t_mid = 0.5 * (t_lo + t_hi);
    const double h = RoundUp(0.5 * (t_hi - t_lo), 3) + 2 * u * std::abs(t_mid);
    return {ShearEnclosure(e, t_mid, h)};
  }
  ThrowUsageError("no sound enclosure for map kind '" + map.kind() + "' (supported: bilipnet, shear)");
}

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

WeightErrorBounds WeightBoundsFor(const DiffeoMap& map) {
  if (const auto* net = dynamic_cast<const BiLipNet*>(&map)) return BoundWeightErrors(*net);
  return {};
}

PointBound SoundPointValue(const DiffeoMap& map, const Eigen::Vector2d& x, double input_error,
                           const WeightErrorBounds* weights) {
  if (const auto* net = dynamic_cast<const BiLipNet*>(&map)) {
    std::optional<WeightErrorBounds> own;
    if (!weights) weights = &own.emplace(BoundWeightErrors(*net));
    const SoundValue v = SoundEvaluate(*net, *weights, x, input_error);
    return {v.value, v.error};
  }
  ModelEdge e{x, x, input_error};
  const SegmentPiece p = Enclose(map, nullptr, e, 0.0, 0.0, nullptr)[0];
  return {p.c, p.error};
}

ClearanceResult BoundaryClearance(const DiffeoMap& map, const geometry::SafeSet& safe_set,
                                  const Normalization& normalization, const Eigen::Vector2d& center,
                                  const ClearanceOptions& options, const WeightErrorBounds* weights_in) {
  DC_THROW_UNLESS(map.dim() == 2);
  DC_THROW_UNLESS(options.tolerance > 0);
  const auto start = std::chrono::steady_clock::now();
  const std::vector<geometry::BoundaryEdge> edges = safe_set.BoundaryEdges();
  std::vector<ModelEdge> model_edges;
  for (const auto& e : edges) model_edges.push_back(ToModelEdge(e, normalization));

  ClearanceResult r;
  r.edges = static_cast<int64_t>(edges.size());
  ClearanceMethod method = options.method;
  if (method == ClearanceMethod::kAuto)
    method = map.is_piecewise_affine() ? ClearanceMethod::kExact : ClearanceMethod::kBranchAndBound;
  if (method == ClearanceMethod::kExact && !map.is_piecewise_affine())
    ThrowUsageError("--method exact needs a piecewise-affine (relu) map; '" + map.kind() +
                    "' is smooth: use branch-and-bound");
  r.method = MethodName(method);

  auto report = [&](const char* stage, int64_t done, int64_t total, double lo, double hi) {
    if (options.progress) options.progress(ProgressUpdate{stage, done, total, lo, hi});
  };
  if (options.run_search || method == ClearanceMethod::kSearch) {
    report("worst-case search", 0, 0, NAN, NAN);
    r.search = SearchBoundaryMinimum(map, edges, normalization, center, options.search);
    r.evaluations += r.search->evaluations;
  }
  Bounds best;
  std::optional<WeightErrorBounds> own_weights;
  const WeightErrorBounds& weights = weights_in ? *weights_in : own_weights.emplace(WeightBoundsFor(map));

  if (method == ClearanceMethod::kSearch) {
    // A double evaluation's value is not a bound: report its rigorous upper bound.
    const auto& s = *r.search;
    const ModelEdge& e = model_edges[s.edge];
    const PointBound v = SoundPointValue(map, e.a + s.t * (e.b - e.a), e.input_error, &weights);
    best.upper = RoundUp((v.value - center).norm() + v.error, 4);
    best.lower = 0;
    best.edge = s.edge;
    best.t = s.t;
    r.proved = false;
  } else if (method == ClearanceMethod::kExact) {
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
      const int chunks = std::max(1, static_cast<int>(std::ceil(64.0 * len / perimeter)));
      for (int c = 0; c < chunks; ++c)
        jobs.push_back({i, static_cast<double>(c) / chunks, c + 1 == chunks ? 1.0 : static_cast<double>(c + 1) / chunks});
    }
    // Pass 1: every piece; errors carried through the layers' structural nu_k.
    struct PieceBound {
      int edge;
      double t_lo, t_hi, lower;
    };
    std::vector<std::vector<PieceBound>> per_job(jobs.size());
    std::mutex mutex;
    int64_t chunks_done = 0;
    tbb::parallel_for(size_t{0}, jobs.size(), [&](size_t j) {
      SweepStats stats;
      const auto pieces = Enclose(map, &weights, model_edges[jobs[j].edge], jobs[j].t_lo, jobs[j].t_hi, &stats);
      Bounds local;
      for (const auto& p : pieces) {
        Bounds one;
        Accumulate(p, jobs[j].edge, center, &one);
        Merge(one, &local);
        per_job[j].push_back({jobs[j].edge, std::max(0.0, p.t_mid - p.h), std::min(1.0, p.t_mid + p.h), one.lower});
      }
      std::lock_guard<std::mutex> lock(mutex);
      Merge(local, &best);
      r.pieces += static_cast<int64_t>(pieces.size());
      r.splits += stats.splits;
      r.relaxed_units += stats.relaxed_units;
      report("exact sweep (edge chunks)", ++chunks_done, static_cast<int64_t>(jobs.size()), best.lower, best.upper);
    });
    // Pass 2: the pieces that could hold the minimum (pass-1 lower bound below
    // the best upper bound) again, with Jacobian-product error bounds. Every
    // other piece keeps its pass-1 lower bound, already >= the upper bound.
    if (const auto* net = dynamic_cast<const BiLipNet*>(&map)) {
      std::vector<PieceBound> candidates;
      double others = std::numeric_limits<double>::infinity();
      for (const auto& job : per_job)
        for (const auto& p : job) {
          if (p.lower < best.upper) candidates.push_back(p);
          else others = std::min(others, p.lower);
        }
      if (!candidates.empty() && candidates.size() <= 1024) {
        Bounds refined;
        SweepOptions precise;
        precise.jacobian_products = true;
        precise.accurate_products = true;
        tbb::parallel_for(size_t{0}, candidates.size(), [&](size_t i) {
          const PieceBound& c = candidates[i];
          const ModelEdge& e = model_edges[c.edge];
          SweepStats stats;
          const auto pieces = SweepSegment(*net, weights, e.a, e.b, c.t_lo, c.t_hi, e.input_error, precise, &stats);
          Bounds local;
          for (const auto& p : pieces) Accumulate(p, c.edge, center, &local);
          std::lock_guard<std::mutex> lock(mutex);
          Merge(local, &refined);
          r.stable_layers += stats.stable_layers;
          r.unstable_layers += stats.unstable_layers;
        });
        r.refined_pieces = static_cast<int64_t>(candidates.size());
        if (refined.upper < best.upper) {
          best.upper = refined.upper;
          best.edge = refined.edge;
          best.t = refined.t;
        }
        best.lower = std::min(others, refined.lower);
        best.max_error = refined.max_error;
      }
    }
    r.proved = true;
    r.gap_closed = true;
  } else {
    // Branch-and-bound: refine the box with the smallest lower bound until the
    // gap closes or the budget runs out.
    struct Box {
      double lower;
      int edge;
      double t_lo, t_hi;
      bool operator<(const Box& o) const { return lower > o.lower; }  // min-heap
    };
    std::priority_queue<Box> queue;
    auto evaluate = [&](int edge, double t_lo, double t_hi) {
      Bounds b;
      for (const auto& p : Enclose(map, &weights, model_edges[edge], t_lo, t_hi, nullptr)) Accumulate(p, edge, center, &b);
      ++r.boxes;
      best.max_error = std::max(best.max_error, b.max_error);
      if (b.upper < best.upper) {
        best.upper = b.upper;
        best.edge = b.edge;
        best.t = b.t;
      }
      queue.push({b.lower, edge, t_lo, t_hi});
    };
    for (int i = 0; i < static_cast<int>(edges.size()); ++i)
      for (int c = 0; c < 16; ++c) evaluate(i, c / 16.0, c == 15 ? 1.0 : (c + 1) / 16.0);
    // Every box's lower bound is sound, so the minimum over the open boxes is a
    // proved lower bound even when the budget stops the refinement early.
    r.proved = true;
    while (!queue.empty()) {
      const Box top = queue.top();
      if (top.lower >= best.upper * (1 - options.tolerance)) {
        r.gap_closed = true;
        break;
      }
      if (r.boxes >= options.max_boxes || Seconds(start) > options.time_limit_seconds) break;
      if (r.boxes % 4096 == 0) report("branch-and-bound (boxes)", r.boxes, options.max_boxes, top.lower, best.upper);
      queue.pop();
      const double mid = 0.5 * (top.t_lo + top.t_hi);
      if (!(mid > top.t_lo && mid < top.t_hi)) {  // cannot split further
        best.lower = std::min(best.lower, top.lower);
        continue;
      }
      evaluate(top.edge, top.t_lo, mid);
      evaluate(top.edge, mid, top.t_hi);
    }
    const double lowest = queue.empty() ? best.upper : queue.top().lower;
    best.lower = std::min({best.lower, lowest, best.upper});
  }

  r.lower_bound = std::max(0.0, best.lower);
  r.upper_bound = best.upper;
  r.max_piece_error = best.max_error;
  const ModelEdge& we = model_edges[best.edge];
  r.witness.edge = best.edge;
  r.witness.t = best.t;
  r.witness.x_world = edges[best.edge].a + best.t * (edges[best.edge].b - edges[best.edge].a);
  r.witness.x_model = we.a + best.t * (we.b - we.a);
  r.witness.value = (map.Evaluate(Eigen::VectorXd(r.witness.x_model)) - center).norm();
  r.worst_case_by = method == ClearanceMethod::kSearch ? r.search->found_by : r.method;
  // If the search found the same worst case (to 1e-9) before the proof, credit it.
  if (method != ClearanceMethod::kSearch && r.search && r.search->value <= r.witness.value * (1 + 1e-9))
    r.worst_case_by = r.search->found_by + " (confirmed by " + r.method + ")";
  r.seconds = Seconds(start);
  return r;
}

CenterCheck CheckCenterPreimage(const DiffeoMap& map, const geometry::SafeSet& safe_set,
                                const Normalization& normalization, const Eigen::Vector2d& center,
                                const std::optional<Eigen::Vector2d>& center_point_world,
                                const WeightErrorBounds* weights_in) {
  CenterCheck out;
  double radius_model = 0;
  if (center_point_world) {
    out.preimage_model = normalization.ToModel(Eigen::VectorXd(*center_point_world));
  } else {
    out.preimage_model = map.Inverse(PointBatch(center)).col(0);
  }
  const double x_err = Gamma(2) * (normalization.scale.cwiseAbs().cwiseProduct(out.preimage_model.cwiseAbs()) +
                                   normalization.offset.cwiseAbs()).norm();
  if (const auto* net = dynamic_cast<const BiLipNet*>(&map)) {
    // |x* - x| <= |g(x) - c| / mu_g for the exact map: mu_g from the exact layer bounds.
    std::optional<WeightErrorBounds> own;
    const WeightErrorBounds& w = weights_in ? *weights_in : own.emplace(BoundWeightErrors(*net));
    double mu = 1;
    for (int k = 0; k < net->depth(); ++k) mu *= (net->mon_layers()[k].mu - w.mon[k].mu);
    mu = RoundDown(mu, 2 * net->depth() + 2);
    const SoundValue v = SoundEvaluate(*net, w, out.preimage_model, 0);
    radius_model = RoundUp(((v.value - center).norm() + v.error) / mu, 6);
  } else if (dynamic_cast<const ShearMap*>(&map)) {
    // Exact inverse x1 = c1, x2 = c2 - phi(c1): only rounding separates the
    // computed preimage from the exact one (and, with a centre point, the
    // rounding of c = g(x_c) itself: propagate through the inverse's Lipschitz bound).
    const double c1 = center.x();
    const Eigen::Vector2d exact_inv(c1, center.y() - ShearMap::Phi(c1));
    const double inv_err = 16 * u * (std::abs(center.y()) + 3 * std::abs(c1) + 3 * c1 * c1 + 1);
    radius_model = RoundUp((exact_inv - out.preimage_model).norm() + inv_err, 4);
  } else {
    out.detail = "no sound preimage bound for map kind " + map.kind();
    return out;
  }
  out.preimage_world = normalization.ToWorld(Eigen::VectorXd(out.preimage_model));
  const double min_scale = normalization.scale.cwiseAbs().minCoeff();
  out.radius_world = RoundUp((radius_model + x_err) / min_scale + 4 * u * out.preimage_world.norm(), 4);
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
