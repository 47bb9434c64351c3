#include <diffeocert/verify/worst_case_search.h>

#include <nlopt.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>

#include <diffeocert/src/error.h>
#include <diffeocert/verify/ipopt_c.h>

namespace diffeocert::verify {

namespace {

// The boundary as one curve: arc-length position -> (edge, t).
class BoundaryCurve {
 public:
  BoundaryCurve(const std::vector<geometry::BoundaryEdge>& edges, const Normalization& n) : edges_(edges) {
    for (const auto& e : edges) {
      a_.push_back(n.ToModel(Eigen::VectorXd(e.a)));
      b_.push_back(n.ToModel(Eigen::VectorXd(e.b)));
      start_.push_back(length_);
      length_ += (e.b - e.a).norm();
    }
  }
  double length() const { return length_; }
  std::pair<int, double> Locate(double s) const {
    int i = static_cast<int>(std::upper_bound(start_.begin(), start_.end(), s) - start_.begin()) - 1;
    i = std::clamp(i, 0, static_cast<int>(edges_.size()) - 1);
    const double len = (edges_[i].b - edges_[i].a).norm();
    return {i, len > 0 ? std::clamp((s - start_[i]) / len, 0.0, 1.0) : 0.0};
  }
  Eigen::Vector2d Model(int edge, double t) const { return a_[edge] + t * (b_[edge] - a_[edge]); }
  Eigen::Vector2d Direction(int edge) const { return b_[edge] - a_[edge]; }
  Eigen::Vector2d World(int edge, double t) const { return edges_[edge].a + t * (edges_[edge].b - edges_[edge].a); }
  int size() const { return static_cast<int>(edges_.size()); }

 private:
  const std::vector<geometry::BoundaryEdge>& edges_;
  std::vector<Eigen::Vector2d> a_, b_;
  std::vector<double> start_;
  double length_ = 0;
};

struct Objective {
  const DiffeoMap& map;
  const BoundaryCurve& curve;
  Eigen::Vector2d center;
  int64_t evaluations = 0;
  double Value(int edge, double t) {
    ++evaluations;
    return (map.Evaluate(Eigen::VectorXd(curve.Model(edge, t))) - center).norm();
  }
};

// min over t in [0, 1] of |g(a + t d) - c|^2 on one edge, for Ipopt.
struct EdgeProblem {
  Objective* f;
  int edge;
  static Bool Value(Index, Number* x, Bool, Number* obj, UserDataPtr data) {
    auto* p = static_cast<EdgeProblem*>(data);
    const double v = p->f->Value(p->edge, x[0]);
    *obj = v * v;
    return TRUE;
  }
  static Bool Gradient(Index, Number* x, Bool, Number* grad, UserDataPtr data) {
    auto* p = static_cast<EdgeProblem*>(data);
    PointBatch y;
    Eigen::MatrixXd J;
    p->f->map.EvaluateWithJacobian(PointBatch(p->f->curve.Model(p->edge, x[0])), &y, &J);
    ++p->f->evaluations;
    const Eigen::Map<const Eigen::Matrix2d> G(J.data());
    grad[0] = 2.0 * (y.col(0) - p->f->center).dot(G * p->f->curve.Direction(p->edge));
    return TRUE;
  }
  static Bool NoConstraints(Index, Number*, Bool, Index, Number*, UserDataPtr) { return TRUE; }
  static Bool NoJacobian(Index, Number*, Bool, Index, Index, Index*, Index*, Number*, UserDataPtr) { return TRUE; }
  static Bool NoHessian(Index, Number*, Bool, Number, Index, Number*, Bool, Index, Index*, Index*, Number*,
                        UserDataPtr) {
    return FALSE;  // limited-memory quasi-Newton instead
  }
};

// Refines t on one edge from t0; returns t0 if Ipopt fails to start.
// `acceptable` > 0: stop at the first iterate whose dual infeasibility is below it.
double RunIpopt(const IpoptC& ipopt, Objective& f, int edge, double t0, int max_iterations, double t_lo = 0.0,
                double t_hi = 1.0, double acceptable = 0) {
  Number lo[1] = {t_lo}, hi[1] = {t_hi};
  IpoptProblem problem =
      ipopt.create(1, lo, hi, 0, nullptr, nullptr, 0, 0, 0, &EdgeProblem::Value, &EdgeProblem::NoConstraints,
                   &EdgeProblem::Gradient, &EdgeProblem::NoJacobian, &EdgeProblem::NoHessian);
  if (!problem) return t0;
  ipopt.SetQuietDefaults(problem, 1e-14, max_iterations);
  // Near a kink of the piecewise-linear g the dual infeasibility cannot reach
  // tol; with `acceptable`, one acceptable iterate ends the refinement instead
  // of a line search that wanders for the rest of the budget.
  if (acceptable > 0) {
    ipopt.Set(problem, "acceptable_tol", acceptable);
    ipopt.Set(problem, "acceptable_iter", 1);
  }
  EdgeProblem data{&f, edge};
  Number x[1] = {t0}, obj = 0;
  ipopt.solve(problem, x, nullptr, &obj, nullptr, nullptr, nullptr, &data);
  ipopt.free(problem);
  return std::isfinite(x[0]) ? std::clamp(x[0], t_lo, t_hi) : t0;
}

// Points per batched evaluation (a few MB of activations for wide models).
constexpr int kChunkPoints = 1 << 14;
// Candidates on one edge closer than this in t are the same start for Ipopt.
constexpr double kDistinct = 0.02;

struct Candidate {
  double value;
  int edge;
  double t;
  WorstCaseSource by;
};

}  // namespace

SearchResult SearchBoundaryMinimum(const DiffeoMap& map, const std::vector<geometry::BoundaryEdge>& edges,
                                   const Normalization& normalization, const Eigen::Vector2d& center,
                                   const SearchOptions& options) {
  DC_THROW_UNLESS(!edges.empty());
  const auto start = std::chrono::steady_clock::now();
  BoundaryCurve curve(edges, normalization);
  Objective f{map, curve, center};

  // 1. Dense seeding: batched evaluations of samples on every edge, in
  //    chunks; each edge keeps its two best distinct samples (Ipopt starts
  //    from distinct candidates only), so memory stays linear in the edges.
  std::vector<Candidate> candidates;
  int64_t samples = 0;
  {
    const int S = std::max(2, options.samples_per_edge);
    const int edges_per_chunk = std::max(1, kChunkPoints / S);
    PointBatch x, y;
    for (int first = 0; first < curve.size(); first += edges_per_chunk) {
      const int last = std::min(curve.size(), first + edges_per_chunk);
      x.resize(2, static_cast<Eigen::Index>(last - first) * S);
      for (int e = first; e < last; ++e)
        for (int i = 0; i < S; ++i) x.col((e - first) * S + i) = curve.Model(e, (i + 0.5) / S);
      map.Evaluate(x, &y);
      for (int e = first; e < last; ++e) {
        Candidate best{std::numeric_limits<double>::infinity(), e, 0, WorstCaseSource::kSampling}, second = best;
        for (int i = 0; i < S; ++i) {
          const Candidate c{(y.col((e - first) * S + i) - center).norm(), e, (i + 0.5) / S, WorstCaseSource::kSampling};
          if (c.value < best.value) {
            if (std::abs(best.t - c.t) >= kDistinct) second = best;
            best = c;
          } else if (c.value < second.value && std::abs(best.t - c.t) >= kDistinct) {
            second = c;
          }
        }
        candidates.push_back(best);
        if (second.value < std::numeric_limits<double>::infinity()) candidates.push_back(second);
      }
    }
    samples = static_cast<int64_t>(curve.size()) * S;
    f.evaluations += samples;
  }
  // 2. NLopt DIRECT-L over the arc length (global, derivative-free: g is only
  //    piecewise smooth).
  {
    nlopt::opt opt(nlopt::GN_DIRECT_L, 1);
    opt.set_lower_bounds(std::vector<double>{0.0});
    opt.set_upper_bounds(std::vector<double>{curve.length()});
    opt.set_maxeval(options.global_evaluations);
    struct Ctx {
      Objective* f;
      const BoundaryCurve* curve;
    } ctx{&f, &curve};
    opt.set_min_objective(
        [](const std::vector<double>& s, std::vector<double>&, void* data) {
          auto* c = static_cast<Ctx*>(data);
          const auto [edge, t] = c->curve->Locate(s[0]);
          return c->f->Value(edge, t);
        },
        &ctx);
    std::vector<double> s{0.5 * curve.length()};
    double best = 0;
    try {
      opt.optimize(s, best);
    } catch (const std::exception&) {
      // nlopt throws on roundoff-limited stops; its best point is still in s.
      best = f.Value(curve.Locate(s[0]).first, curve.Locate(s[0]).second);
    }
    const auto [edge, t] = curve.Locate(s[0]);
    candidates.push_back({best, edge, t, WorstCaseSource::kNloptDirectL});
  }
  // 3. Ipopt from the best distinct candidates.
  std::sort(candidates.begin(), candidates.end(), [](const auto& a, const auto& b) { return a.value < b.value; });
  const IpoptC& ipopt = IpoptC::Get();
  std::vector<Candidate> refined;
  std::vector<std::pair<int, double>> tried;
  for (const auto& c : candidates) {
    if (static_cast<int>(refined.size()) >= options.starts) break;
    bool near = false;
    for (const auto& [e, t] : tried) near |= (e == c.edge && std::abs(t - c.t) < kDistinct);
    if (near) continue;
    tried.push_back({c.edge, c.t});
    const double t = RunIpopt(ipopt, f, c.edge, c.t, 100);
    refined.push_back({f.Value(c.edge, t), c.edge, t, WorstCaseSource::kIpopt});
  }
  candidates.insert(candidates.end(), refined.begin(), refined.end());
  const auto best = *std::min_element(candidates.begin(), candidates.end(),
                                      [](const auto& a, const auto& b) { return a.value < b.value; });
  SearchResult r;
  r.value = best.value;
  r.edge = best.edge;
  r.t = best.t;
  r.x_world = curve.World(best.edge, best.t);
  r.found_by = best.by;
  r.evaluations = f.evaluations;
  r.samples = samples;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

EdgeSampling SampleEdges(const DiffeoMap& map, const std::vector<geometry::BoundaryEdge>& edges,
                         const Normalization& normalization, const Eigen::Vector2d& center,
                         const SearchOptions& options, const EdgeShard& shard) {
  DC_THROW_UNLESS(!edges.empty() && options.cross_check_min_samples >= 1 && options.cross_check_samples_per_edge >= 0);
  ThrowUnlessValid(shard);
  const BoundaryCurve curve(edges, normalization);
  const int64_t total = std::max<int64_t>(
      options.cross_check_min_samples,
      static_cast<int64_t>(std::ceil(options.cross_check_samples_per_edge * static_cast<double>(curve.size()))));
  const double step = curve.length() / static_cast<double>(total);
  EdgeSampling out;
  PointBatch x(2, kChunkPoints), y;
  std::vector<std::pair<int, double>> where;
  where.reserve(kChunkPoints);
  auto flush = [&] {
    if (where.empty()) return;
    map.Evaluate(x.leftCols(static_cast<Eigen::Index>(where.size())), &y);
    for (size_t k = 0; k < where.size(); ++k) {
      const double v = (y.col(static_cast<Eigen::Index>(k)) - center).norm();
      // Ties to the smaller (edge, t): the result does not depend on the split.
      if (v < out.value || (v == out.value && where[k] < std::make_pair(out.edge, out.t))) {
        out.value = v;
        out.edge = where[k].first;
        out.t = where[k].second;
      }
    }
    out.samples += static_cast<int64_t>(where.size());
    where.clear();
  };
  // One forward walk over the edges (arc lengths summed in edge order, the
  // same in every shard); only the shard's edges are evaluated.
  int64_t k = 0;
  double edge_start = 0;
  for (int e = 0; e < curve.size() && k < total; ++e) {
    const double len = (edges[e].b - edges[e].a).norm();
    for (; k < total; ++k) {
      const double s = (static_cast<double>(k) + 0.5) * step;
      if (s >= edge_start + len && e + 1 < curve.size()) break;
      if (!shard.Contains(e) || len <= 0) continue;
      if (where.size() == static_cast<size_t>(kChunkPoints)) flush();
      const double t = std::clamp((s - edge_start) / len, 0.0, 1.0);
      x.col(static_cast<Eigen::Index>(where.size())) = curve.Model(e, t);
      where.emplace_back(e, t);
    }
    edge_start += len;
  }
  flush();
  return out;
}

EdgeRefinement CheckWitnessPiece(const DiffeoMap& map, const std::vector<geometry::BoundaryEdge>& edges,
                                 const Normalization& normalization, const Eigen::Vector2d& center, int edge,
                                 double t_lo, double t_hi, double t0, const SearchOptions& options) {
  DC_THROW_UNLESS(edge >= 0 && edge < static_cast<int>(edges.size()) && options.cross_check_piece_points >= 0);
  DC_THROW_UNLESS(0 <= t_lo && t_lo <= t0 && t0 <= t_hi && t_hi <= 1);
  const BoundaryCurve curve(edges, normalization);
  // The witness and points across its piece, in one batch.
  const int K = options.cross_check_piece_points;
  PointBatch x(2, K + 1), y;
  std::vector<double> ts(static_cast<size_t>(K + 1));
  ts[0] = t0;
  for (int i = 0; i < K; ++i) ts[static_cast<size_t>(i + 1)] = t_lo + (t_hi - t_lo) * (i + 0.5) / K;
  for (int i = 0; i <= K; ++i) x.col(i) = curve.Model(edge, ts[static_cast<size_t>(i)]);
  map.Evaluate(x, &y);
  EdgeRefinement r;
  r.evaluations = K + 1;
  for (int i = 0; i <= K; ++i) {
    const double v = (y.col(i) - center).norm();
    if (v < r.value) {
      r.value = v;
      r.t = ts[static_cast<size_t>(i)];
    }
  }
  if (options.cross_check_ipopt) {
    // The piece's ends are kinks of g (where the minimum often sits): keep
    // Ipopt a hair inside, where g is smooth and its gradient is the piece's.
    const double inset = 1e-9 * (t_hi - t_lo);
    const double lo = t_lo + inset, hi = t_hi - inset;
    if (hi > lo) {
      Objective f{map, curve, center};
      const double t =
          RunIpopt(IpoptC::Get(), f, edge, std::clamp(r.t, lo, hi), options.cross_check_iterations, lo, hi, 1e-4);
      const double v = f.Value(edge, t);
      r.evaluations += f.evaluations;
      if (v < r.value) {
        r.value = v;
        r.t = t;
        r.ipopt = true;
      }
    }
  }
  return r;
}

const char* SearchRoleName(SearchRole r) {
  switch (r) {
    case SearchRole::kEngine:
      return "engine";
    case SearchRole::kGapSearch:
      return "gap-search";
    case SearchRole::kCrossCheck:
      return "cross-check";
    case SearchRole::kFull:
      return "full";
  }
  return "?";
}

}  // namespace diffeocert::verify
