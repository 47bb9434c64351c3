#include "verify/worst_case_search.h"

#include <coin/IpIpoptApplication.hpp>
#include <coin/IpTNLP.hpp>
#include <nlopt.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "src/error.h"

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
class EdgeProblem : public Ipopt::TNLP {
 public:
  EdgeProblem(Objective& f, int edge, double t0) : f_(f), edge_(edge), t0_(t0), best_t_(t0) {}
  double best_t() const { return best_t_; }

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = 1;
    m = 0;
    nnz_jac = 0;
    nnz_h = 0;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index, Ipopt::Number*,
                       Ipopt::Number*) override {
    x_l[0] = 0.0;
    x_u[0] = 1.0;
    return true;
  }
  bool get_starting_point(Ipopt::Index, bool, Ipopt::Number* x, bool, Ipopt::Number*, Ipopt::Number*,
                          Ipopt::Index, bool, Ipopt::Number*) override {
    x[0] = t0_;
    return true;
  }
  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& obj) override {
    const double v = f_.Value(edge_, x[0]);
    obj = v * v;
    return true;
  }
  bool eval_grad_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number* grad) override {
    PointBatch y;
    Eigen::MatrixXd J;
    f_.map.EvaluateWithJacobian(PointBatch(f_.curve.Model(edge_, x[0])), &y, &J);
    ++f_.evaluations;
    const Eigen::Map<const Eigen::Matrix2d> G(J.data());
    grad[0] = 2.0 * (y.col(0) - f_.center).dot(G * f_.curve.Direction(edge_));
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Number*) override { return true; }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Index, Ipopt::Index*,
                  Ipopt::Index*, Ipopt::Number*) override {
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index, const Ipopt::Number* x, const Ipopt::Number*,
                         const Ipopt::Number*, Ipopt::Index, const Ipopt::Number*, const Ipopt::Number*,
                         Ipopt::Number, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    best_t_ = x[0];
  }

 private:
  Objective& f_;
  int edge_;
  double t0_, best_t_;
};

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

  // 1. Dense seeding: one batched evaluation of samples on every edge.
  std::vector<Candidate> candidates;
  {
    const int S = std::max(2, options.samples_per_edge);
    PointBatch x(2, static_cast<Eigen::Index>(curve.size()) * S), y;
    for (int e = 0; e < curve.size(); ++e)
      for (int i = 0; i < S; ++i) x.col(e * S + i) = curve.Model(e, (i + 0.5) / S);
    map.Evaluate(x, &y);
    f.evaluations += x.cols();
    for (int e = 0; e < curve.size(); ++e)
      for (int i = 0; i < S; ++i)
        candidates.push_back({(y.col(e * S + i) - center).norm(), e, (i + 0.5) / S, WorstCaseSource::kSampling});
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
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetStringValue("hessian_approximation", "limited-memory");
  app->Options()->SetNumericValue("tol", 1e-14);
  app->Options()->SetIntegerValue("max_iter", 100);
  const bool ipopt_ok = app->Initialize() == Ipopt::Solve_Succeeded;
  std::vector<Candidate> refined;
  std::vector<std::pair<int, double>> tried;
  for (const auto& c : candidates) {
    if (static_cast<int>(refined.size()) >= options.starts || !ipopt_ok) break;
    bool near = false;
    for (const auto& [e, t] : tried) near |= (e == c.edge && std::abs(t - c.t) < 0.02);
    if (near) continue;
    tried.push_back({c.edge, c.t});
    Ipopt::SmartPtr<EdgeProblem> problem = new EdgeProblem(f, c.edge, c.t);
    app->OptimizeTNLP(problem);
    refined.push_back({f.Value(c.edge, problem->best_t()), c.edge, problem->best_t(), WorstCaseSource::kIpopt});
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
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace diffeocert::verify
