#include <diffeocert/reports/dynamics_json.h>

namespace diffeocert::reports {

namespace {

nlohmann::json Vec(const Eigen::Vector2d& v) { return {v.x(), v.y()}; }

}  // namespace

nlohmann::json GradientFlowJson(const verify::GradientFlowResult& r) {
  nlohmann::json natural = {{"status", "certified"},
                            {"statement", verify::NaturalGradientStatement()},
                            {"max_outward_sampled", r.natural_max_outward_sampled},
                            {"max_outward_sampled_at_world", Vec(r.natural_max_at_world)}};
  nlohmann::json gradient = {{"max_outward", r.gradient_max_outward}, {"found_by", r.found_by}};
  if (r.gradient_witness) {
    const auto& w = *r.gradient_witness;
    gradient["status"] = "violated";
    gradient["statement"] =
        "the gradient flow xdot = -lambda grad_x (1/2)|g(x) - g(x*)|^2 points out of X' at the witness boundary "
        "point for the witness goal in X': X' is not forward invariant under it (re-evaluate with eval/inverse)";
    gradient["witness"] = {{"boundary_world", Vec(w.boundary_world)},
                           {"boundary_model", Vec(w.boundary_model)},
                           {"boundary_angle", w.angle},
                           {"boundary_residual", w.boundary_residual},
                           {"goal_world", Vec(w.goal_world)},
                           {"goal_model", Vec(w.goal_model)},
                           {"goal_distance", w.goal_distance},
                           {"goal_in_x_prime", w.goal_in_x_prime},
                           {"outward", w.outward}};
  } else {
    gradient["status"] = "inconclusive";
    gradient["statement"] =
        "no boundary point and goal found where the gradient flow points out of X' (a search, not a proof)";
  }
  return {{"status", "certified"},
          {"statement",
           "S9: X' is forward invariant under the natural gradient flow for every goal in X' (certified by the "
           "identity below); the standard gradient flow of the same potential is searched for a boundary point and "
           "goal where it points outward"},
          {"method",
           "boundary of X' by the angle, x = g^{-1}(c + r (cos a, sin a)); the sup over goals with "
           "|z* - c| <= rho r in closed form (w = A u / |A u|); dense batched samples of a" +
               std::string(r.global_evaluations > 0 ? ", NLopt DIRECT-L" : "") + (r.starts > 0 ? ", Ipopt" : "") +
               (r.global_evaluations > 0 || r.starts > 0 ? "" : " (NLopt DIRECT-L and Ipopt with --full-search)") +
               "; the witness re-evaluated from scratch"},
          {"goal_radius_fraction", r.goal_radius_fraction},
          {"lambda", r.lambda},
          {"natural_gradient", natural},
          {"gradient", gradient},
          {"evaluations", r.evaluations},
          {"seconds", r.seconds}};
}

nlohmann::json MovingGoalJson(const verify::MovingGoalResult& r) {
  const auto& b = r.bound;
  const auto& s = r.sampled;
  return {{"status", b.kappa_certified ? "certified" : "measured"},
          {"statement", b.Statement()},
          {"method", "Thm 2 with kappa from " + b.kappa_source + "; sampled on a test goal path"},
          {"kappa", b.kappa},
          {"kappa_source", b.kappa_source},
          {"goal_speed_bound", b.goal_speed_bound},
          {"lambda", b.lambda},
          {"tracking_floor", b.Floor()},
          {"sampled",
           {{"status", "measured"},
            {"test_path", r.test_path},
            {"start_world", Vec(r.start_world)},
            {"t_final", r.t_final},
            {"samples", s.samples},
            {"max_error", s.max_error},
            {"max_ratio_to_bound", s.max_ratio},
            {"at_time", s.at_time},
            {"final_error", s.final_error},
            {"z_max_ratio", s.z_max_ratio},
            {"bound_holds", s.holds()}}},
          {"seconds", r.seconds}};
}

}  // namespace diffeocert::reports
