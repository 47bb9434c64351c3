#include <diffeocert/verify/gradient_flow.h>

#include <nlopt.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include <diffeocert/src/error.h>
#include <diffeocert/verify/certified_set.h>
#include <diffeocert/verify/coverage.h>
#include <diffeocert/verify/ipopt_c.h>

namespace diffeocert::verify {

namespace {

struct FieldParts {
  Eigen::Vector2d gc;  // g(x) - c
  Eigen::Matrix2d G;
};

FieldParts Parts(const DiffeoMap& map, const Eigen::Vector2d& center, const Eigen::Vector2d& x_model) {
  PointBatch y;
  Eigen::MatrixXd J;
  map.EvaluateWithJacobian(PointBatch(x_model), &y, &J);
  return {y.col(0) - center, Eigen::Map<const Eigen::Matrix2d>(J.col(0).data())};
}

// The boundary of X' by its angle: g^{-1}(c + r (cos a, sin a)), and the
// closed-form sup over goals of the gradient flow's outward component there.
class BoundaryObjective {
 public:
  BoundaryObjective(const DiffeoMap& map, const Normalization& n, const Eigen::Vector2d& center, double radius,
                    const GradientFlowOptions& o)
      : map_(map), D_(CheckedScale(n)), center_(center), radius_(radius), o_(o) {}

  // Values at the S angles 2 pi (i + 0.5) / S: one batched inverse of the
  // circle (warm-started, verify/coverage.h), with g and G at its points
  // (what its Newton steps evaluated there, else evaluated).
  void Batch(int S, std::vector<double>* gradient, std::vector<double>* natural) {
    const Eigen::Index N = S;
    PointEvaluation at;
    PreimagesOfCircle(map_, center_, radius_, S, 0.5, nullptr, &at);
    const PointBatch& y = at.value;
    const Eigen::MatrixXd& J = at.jacobian;
    evaluations_ += 2 * N;
    gradient->resize(N);
    natural->resize(N);
    for (Eigen::Index i = 0; i < N; ++i) {
      const Eigen::Map<const Eigen::Matrix2d> G(J.col(i).data());
      (*gradient)[i] = GradientSup(y.col(i) - center_, G);
      (*natural)[i] = NaturalSup(y.col(i) - center_, G);
    }
  }
  double Gradient(double angle) {
    const Eigen::Vector2d z = center_ + radius_ * Eigen::Vector2d(std::cos(angle), std::sin(angle));
    const Eigen::Vector2d x = map_.Inverse(PointBatch(z)).col(0);
    const FieldParts p = Parts(map_, center_, x);
    evaluations_ += 2;
    return GradientSup(p.gc, p.G);
  }
  // The goal direction w = A u / |A u| that attains the sup at this boundary point.
  Eigen::Vector2d BestGoalDirection(const Eigen::Vector2d& gc, const Eigen::Matrix2d& G) const {
    const Eigen::Vector2d Au = A(G) * gc.normalized();
    return Au.normalized();
  }
  int64_t evaluations() const { return evaluations_; }

 private:
  Eigen::Matrix2d A(const Eigen::Matrix2d& G) const {
    return G * D_.array().square().matrix().asDiagonal() * G.transpose();
  }
  // lambda |gc| (rho |A u| - u^T A u) / |D G^T u|, u = gc / |gc| (|gc| = r up to the inverse's residual).
  double GradientSup(const Eigen::Vector2d& gc, const Eigen::Matrix2d& G) const {
    const double r = gc.norm();
    const Eigen::Vector2d u = gc / r;
    const Eigen::Vector2d Au = A(G) * u;
    const double normal = (D_.asDiagonal() * (G.transpose() * u)).norm();
    return o_.lambda * r * (o_.goal_radius_fraction * Au.norm() - u.dot(Au)) / normal;
  }
  // Worst goal for the natural flow on the same ball: w = u, -lambda r (1 - rho) / |D G^T u|.
  double NaturalSup(const Eigen::Vector2d& gc, const Eigen::Matrix2d& G) const {
    const double r = gc.norm();
    const Eigen::Vector2d u = gc / r;
    const double normal = (D_.asDiagonal() * (G.transpose() * u)).norm();
    return -o_.lambda * r * (1.0 - o_.goal_radius_fraction) / normal;
  }

  // Fixed size: GCC 12 reports a (false) out-of-bounds packet load for the
  // dynamic-size diagonal in the SSE2 (portable) build.
  static Eigen::Vector2d CheckedScale(const Normalization& n) {
    DC_THROW_UNLESS(n.scale.size() == 2);
    return n.scale;
  }

  const DiffeoMap& map_;
  Eigen::Vector2d D_;
  Eigen::Vector2d center_;
  double radius_;
  GradientFlowOptions o_;
  int64_t evaluations_ = 0;
};

// Ipopt (its C interface, opened on first use: verify/ipopt_c.h): maximise
// F(angle) on a window around a candidate. F is smooth inside each linear
// region of a relu map (G constant, u(angle) smooth), so a central-difference
// gradient and a limited-memory Hessian suffice.
struct AngleProblem {
  BoundaryObjective* f;
  static Bool Value(Index, Number* x, Bool, Number* obj, UserDataPtr data) {
    *obj = -static_cast<AngleProblem*>(data)->f->Gradient(x[0]);
    return TRUE;
  }
  static Bool Derivative(Index, Number* x, Bool, Number* grad, UserDataPtr data) {
    BoundaryObjective& f = *static_cast<AngleProblem*>(data)->f;
    const double h = 1e-7 * std::max(1.0, std::abs(x[0]));
    grad[0] = -(f.Gradient(x[0] + h) - f.Gradient(x[0] - h)) / (2 * h);
    return TRUE;
  }
  static Bool NoConstraints(Index, Number*, Bool, Index, Number*, UserDataPtr) { return TRUE; }
  static Bool NoJacobian(Index, Number*, Bool, Index, Index, Index*, Index*, Number*, UserDataPtr) { return TRUE; }
  static Bool NoHessian(Index, Number*, Bool, Number, Index, Number*, Bool, Index, Index*, Index*, Number*,
                        UserDataPtr) {
    return FALSE;  // limited-memory quasi-Newton instead
  }
};

// The best angle Ipopt reaches from a0 within [a0 - half_width, a0 + half_width]; a0 if it cannot start.
double RefineAngle(const IpoptC& ipopt, BoundaryObjective& f, double a0, double half_width) {
  Number lo[1] = {a0 - half_width}, hi[1] = {a0 + half_width};
  IpoptProblem problem =
      ipopt.create(1, lo, hi, 0, nullptr, nullptr, 0, 0, 0, &AngleProblem::Value, &AngleProblem::NoConstraints,
                   &AngleProblem::Derivative, &AngleProblem::NoJacobian, &AngleProblem::NoHessian);
  if (!problem) return a0;
  ipopt.SetQuietDefaults(problem, 1e-12, 60);
  AngleProblem data{&f};
  Number x[1] = {a0}, obj = 0;
  ipopt.solve(problem, x, nullptr, &obj, nullptr, nullptr, nullptr, &data);
  ipopt.free(problem);
  return std::isfinite(x[0]) ? std::clamp(x[0], lo[0], hi[0]) : a0;
}

struct Candidate {
  double value;
  double angle;
  const char* by;
};

}  // namespace

bool GradientFlowOptions::IsValid(std::string* error) const {
  if (!(lambda > 0) || !std::isfinite(lambda)) return Invalid(error, "gradient flow: lambda must be a positive number");
  if (samples < 16) return Invalid(error, "gradient flow: samples must be >= 16");
  if (global_evaluations < 0 || starts < 0)
    return Invalid(error, "gradient flow: global_evaluations and starts must be >= 0");
  if (!(goal_radius_fraction > 0 && goal_radius_fraction < 1))
    return Invalid(error, "gradient flow: goal_radius_fraction must be in (0, 1)");
  return true;
}

double GradientFlowOutward(const DiffeoMap& map, const Normalization& n, const Eigen::Vector2d& center,
                           const Eigen::Vector2d& x_model, const Eigen::Vector2d& goal_model, double lambda) {
  const FieldParts p = Parts(map, center, x_model);
  const Eigen::Vector2d z_goal = map.Evaluate(Eigen::VectorXd(goal_model));
  const Eigen::Vector2d D = n.scale;
  // World-space field and normal: xdot = -lambda D G^T (g - z*), n ~ D G^T (g - c).
  const Eigen::Vector2d xdot = -lambda * (D.asDiagonal() * (p.G.transpose() * (p.gc + center - z_goal)));
  const Eigen::Vector2d normal = (D.asDiagonal() * (p.G.transpose() * p.gc)).normalized();
  return normal.dot(xdot);
}

double NaturalGradientOutward(const DiffeoMap& map, const Normalization& n, const Eigen::Vector2d& center,
                              const Eigen::Vector2d& x_model, const Eigen::Vector2d& goal_model, double lambda) {
  const FieldParts p = Parts(map, center, x_model);
  const Eigen::Vector2d z_goal = map.Evaluate(Eigen::VectorXd(goal_model));
  const Eigen::Vector2d D = n.scale;
  // World-space field: xdot = lambda D^{-1} G^{-1} (z* - g).
  const Eigen::Vector2d xdot = lambda * (p.G.partialPivLu().solve(z_goal - center - p.gc)).cwiseQuotient(D);
  const Eigen::Vector2d normal = (D.asDiagonal() * (p.G.transpose() * p.gc)).normalized();
  return normal.dot(xdot);
}

const char* NaturalGradientStatement() {
  return "on the boundary of X', g(x) - c = r u with |u| = 1, and the natural gradient flow satisfies "
         "G(x) xdot_model = lambda (z* - g(x)) (push-forward identity), so its outward normal component is "
         "n . xdot = -lambda (r^2 - <z* - c, g(x) - c>) / |D G(x)^T (g(x) - c)|; for every goal in X' "
         "(|z* - c| < r) Cauchy-Schwarz gives <z* - c, g(x) - c> <= |z* - c| r < r^2, and G(x) is invertible, so "
         "the component is negative at every boundary point for every goal: X' is forward invariant (Nagumo). "
         "An identity of the exact flow; no rounding enters the argument";
}

GradientFlowResult CompareGradientFlows(const DiffeoMap& map, const Normalization& normalization,
                                        const Eigen::Vector2d& center, double radius,
                                        const GradientFlowOptions& options, const MapEnclosure* enclosure) {
  ThrowUnlessValid(options);
  DC_THROW_UNLESS(map.dim() == 2 && radius > 0);
  if (enclosure && &enclosure->map() != &map) enclosure = nullptr;  // another map's: not usable
  const auto start = std::chrono::steady_clock::now();
  BoundaryObjective f(map, normalization, center, radius, options);
  GradientFlowResult r;
  r.lambda = options.lambda;
  r.radius = radius;
  r.goal_radius_fraction = options.goal_radius_fraction;
  r.global_evaluations = options.global_evaluations;
  r.starts = options.starts;

  // 1. Dense batched samples of the boundary angle.
  std::vector<Candidate> candidates;
  const int S = options.samples;
  std::vector<double> angles(S), grad, nat;
  for (int i = 0; i < S; ++i) angles[i] = 2 * M_PI * (i + 0.5) / S;
  f.Batch(S, &grad, &nat);
  r.natural_max_outward_sampled = -std::numeric_limits<double>::infinity();
  int nat_best = 0;
  for (int i = 0; i < S; ++i) {
    candidates.push_back({grad[i], angles[i], "sampling"});
    if (nat[i] > r.natural_max_outward_sampled) {
      r.natural_max_outward_sampled = nat[i];
      nat_best = i;
    }
  }
  {
    const Eigen::Vector2d z = center + radius * Eigen::Vector2d(std::cos(angles[nat_best]), std::sin(angles[nat_best]));
    r.natural_max_at_world = normalization.ToWorld(Eigen::VectorXd(map.Inverse(PointBatch(z)).col(0)));
  }
  // 2. NLopt DIRECT-L over the angle (global, derivative-free).
  if (options.global_evaluations > 0) {
    nlopt::opt opt(nlopt::GN_DIRECT_L, 1);
    opt.set_lower_bounds(std::vector<double>{0.0});
    opt.set_upper_bounds(std::vector<double>{2 * M_PI});
    opt.set_maxeval(options.global_evaluations);
    opt.set_max_objective([](const std::vector<double>& a, std::vector<double>&,
                             void* data) { return static_cast<BoundaryObjective*>(data)->Gradient(a[0]); },
                          &f);
    std::vector<double> a{M_PI};
    double best = 0;
    try {
      opt.optimize(a, best);
    } catch (const std::exception&) {
      best = f.Gradient(a[0]);  // roundoff-limited stop: the best point is still in a
    }
    candidates.push_back({best, a[0], "nlopt-direct-l"});
  }
  // 3. Ipopt from the best distinct candidates, on a window of a few sample spacings.
  std::sort(candidates.begin(), candidates.end(), [](const auto& a, const auto& b) { return a.value > b.value; });
  if (options.starts > 0) {
    const IpoptC& ipopt = IpoptC::Get();
    const double window = 4 * M_PI / S;
    std::vector<Candidate> refined;
    std::vector<double> tried;
    for (const auto& c : candidates) {
      if (static_cast<int>(refined.size()) >= options.starts) break;
      bool near = false;
      for (double t : tried) near |= std::abs(std::remainder(t - c.angle, 2 * M_PI)) < window;
      if (near) continue;
      tried.push_back(c.angle);
      const double a = RefineAngle(ipopt, f, c.angle, window);
      refined.push_back({f.Gradient(a), a, "ipopt"});
    }
    candidates.insert(candidates.end(), refined.begin(), refined.end());
  }
  const Candidate best = *std::max_element(candidates.begin(), candidates.end(),
                                           [](const auto& a, const auto& b) { return a.value < b.value; });
  r.gradient_max_outward = best.value;
  r.found_by = best.by;
  if (best.value > 0) {
    // The witness from scratch: the boundary point, the goal that attains the
    // sup there, and the outward component re-evaluated at that pair.
    FlowWitness w;
    w.angle = best.angle;
    const Eigen::Vector2d zb = center + radius * Eigen::Vector2d(std::cos(best.angle), std::sin(best.angle));
    w.boundary_model = map.Inverse(PointBatch(zb)).col(0);
    const FieldParts p = Parts(map, center, w.boundary_model);
    const Eigen::Vector2d dir = f.BestGoalDirection(p.gc, p.G);
    const Eigen::Vector2d zg = center + options.goal_radius_fraction * radius * dir;
    w.goal_model = map.Inverse(PointBatch(zg)).col(0);
    w.boundary_world = normalization.ToWorld(Eigen::VectorXd(w.boundary_model));
    w.goal_world = normalization.ToWorld(Eigen::VectorXd(w.goal_model));
    w.outward = GradientFlowOutward(map, normalization, center, w.boundary_model, w.goal_model, options.lambda);
    w.boundary_residual = std::abs(p.gc.norm() - radius);
    w.goal_distance = (map.Evaluate(Eigen::VectorXd(w.goal_model)) - center).norm();
    w.goal_in_x_prime = (enclosure ? CheckInCertifiedSet(*enclosure, normalization, center, radius, w.goal_world)
                                   : CheckInCertifiedSet(map, normalization, center, radius, w.goal_world))
                            .inside();
    if (w.outward > 0) r.gradient_witness = w;
  }
  r.evaluations = f.evaluations();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace diffeocert::verify
