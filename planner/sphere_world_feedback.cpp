#include <diffeocert/planner/sphere_world_feedback.h>

#include <Eigen/Dense>
#include <array>
#include <boost/numeric/odeint.hpp>
#include <cmath>

#include <diffeocert/planner/speed_limit.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/parse_number.h>

namespace diffeocert {

NavigationFunction::NavigationFunction(const SphereWorldGraph& graph, const Eigen::Vector2d& goal, double exponent)
    : graph_(&graph), k_(exponent) {
  if (!(exponent >= 1) || !std::isfinite(exponent))
    ThrowUsageError("navigation function: exponent k must be >= 1, got " + FormatNumber(exponent));
  const std::string why = graph.Inadmissible(goal);
  if (!why.empty()) ThrowDataError("navigation function: goal: " + why);
  goal_u_ = (goal - graph.set().ball_center) / graph.set().ball_radius;
}

void NavigationFunction::Terms(const Eigen::Vector2d& z, double* gamma, double* beta, Eigen::Vector2d* grad_gamma,
                               Eigen::Vector2d* grad_beta) const {
  const double R = graph_->set().ball_radius;
  const Eigen::Vector2d u = (z - graph_->set().ball_center) / R;
  *gamma = (u - goal_u_).squaredNorm();
  *grad_gamma = 2 * (u - goal_u_);
  // beta and its gradient by the product rule, one factor at a time.
  double b = 1 - u.squaredNorm();
  Eigen::Vector2d gb = -2 * u;
  for (int i = 0; i < graph_->disks(); ++i) {
    const Eigen::Vector2d ui =
        (graph_->set().world.disks[static_cast<size_t>(i)].center - graph_->set().ball_center) / R;
    const double ri = graph_->inflated_radius(i) / R;
    const double bi = (u - ui).squaredNorm() - ri * ri;
    gb = gb * bi + b * 2 * (u - ui);
    b *= bi;
  }
  *beta = b;
  *grad_beta = gb;
}

double NavigationFunction::Beta(const Eigen::Vector2d& z) const {
  double gamma, beta;
  Eigen::Vector2d gg, gb;
  Terms(z, &gamma, &beta, &gg, &gb);
  return beta;
}

double NavigationFunction::Value(const Eigen::Vector2d& z) const {
  double gamma, beta;
  Eigen::Vector2d gg, gb;
  Terms(z, &gamma, &beta, &gg, &gb);
  return gamma / std::pow(std::pow(gamma, k_) + beta, 1 / k_);
}

Eigen::Vector2d NavigationFunction::Gradient(const Eigen::Vector2d& z) const {
  double gamma, beta;
  Eigen::Vector2d gg, gb;
  Terms(z, &gamma, &beta, &gg, &gb);
  const double S = std::pow(gamma, k_) + beta;
  // d/dz = (1/R) d/du.
  return std::pow(S, -1 / k_ - 1) * (beta * gg - (gamma / k_) * gb) / graph_->set().ball_radius;
}

bool FeedbackOptions::IsValid(std::string* error) const {
  if (!(lambda > 0) || !std::isfinite(lambda))
    return Invalid(error, "feedback: lambda must be a positive number, got " + FormatNumber(lambda));
  if (!(exponent >= 1) || !std::isfinite(exponent))
    return Invalid(error, "feedback: exponent k must be >= 1, got " + FormatNumber(exponent));
  if (!(speed_limit >= 0) || !std::isfinite(speed_limit))
    return Invalid(error, "feedback: speed_limit must be 0 (none) or a finite number > 0");
  if (!integration.IsValid(error)) return false;
  return true;
}

ClosedLoopTrajectory IntegrateSphereWorldFeedback(const DiffeoMap& g, const Normalization& n,
                                                  const SphereWorldGraph& graph, const Eigen::Vector2d& start_world,
                                                  const Eigen::Vector2d& goal_world, const Eigen::VectorXd& times,
                                                  const FeedbackOptions& o) {
  ThrowUnlessValid(o);
  DC_THROW_UNLESS(g.dim() == 2 && n.scale.size() == 2);
  if (times.size() < 1 || times(0) != 0.0) ThrowUsageError("feedback: observation times must start at 0");
  for (Eigen::Index k = 1; k < times.size(); ++k)
    if (!(times(k) > times(k - 1))) ThrowUsageError("feedback: observation times must increase");
  const Eigen::Vector2d x0 = n.ToModel(Eigen::VectorXd(start_world));
  const Eigen::Vector2d z0 = g.Evaluate(Eigen::VectorXd(x0));
  const Eigen::Vector2d z_goal = g.Evaluate(n.ToModel(Eigen::VectorXd(goal_world)));
  const std::string why = graph.Inadmissible(z0);
  if (!why.empty())
    ThrowDataError("feedback: start (" + FormatNumber(start_world.x()) + ", " + FormatNumber(start_world.y()) +
                   "): " + why);
  const NavigationFunction phi(graph, z_goal, o.exponent);
  namespace odeint = boost::numeric::odeint;
  using State = std::array<double, 2>;
  ClosedLoopTrajectory out;
  out.t = times;
  Eigen::Matrix2Xd X(2, times.size());
  auto rhs = [&](const State& x, State& dxdt, double) {
    ++out.field_evaluations;
    PointBatch y;
    Eigen::MatrixXd J;
    g.EvaluateWithJacobian(Eigen::Vector2d(x[0], x[1]), &y, &J);
    const Eigen::Map<const Eigen::Matrix2d> G(J.col(0).data());
    const Eigen::Vector2d f =
        planner::CapWorldSpeed(G.partialPivLu().solve(-o.lambda * phi.Gradient(y.col(0))), n.scale, o.speed_limit);
    dxdt = {f.x(), f.y()};
  };
  auto stepper = odeint::make_dense_output(o.integration.absolute_tolerance, o.integration.relative_tolerance,
                                           odeint::runge_kutta_dopri5<State>());
  State x{x0.x(), x0.y()};
  Eigen::Index observed = 0;
  auto observer = [&](const State& s, double) {
    if (observed < X.cols()) X.col(observed++) = Eigen::Vector2d(s[0], s[1]);
  };
  std::vector<double> ts(times.data(), times.data() + times.size());
  try {
    out.steps = static_cast<int64_t>(odeint::integrate_times(
        stepper, rhs, x, ts.begin(), ts.end(), o.integration.initial_step, observer,
        odeint::max_step_checker(static_cast<int>(std::min<int64_t>(o.integration.max_steps, 1 << 30)))));
  } catch (const odeint::step_adjustment_error& e) {
    ThrowUsageError(std::string("feedback: the integration made no progress (") + e.what() +
                    "); loosen the tolerances or raise max_steps");
  } catch (const odeint::no_progress_error& e) {
    ThrowUsageError(std::string("feedback: more than max_steps steps between two observation times (") + e.what() +
                    ")");
  }
  out.x_world = n.ToWorld(Eigen::MatrixXd(X));
  return out;
}

}  // namespace diffeocert
