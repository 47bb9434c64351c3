#include <diffeocert/train/planner_report.h>

#include <chrono>
#include <nlohmann/json.hpp>

#include <diffeocert/src/error.h>
#include <diffeocert/verify/certificate.h>

namespace diffeocert::train {

using json = nlohmann::json;

PlannerReport EvaluatePlanner(const DiffeoMap& g, const geometry::SafeSet& set, const Normalization& normalization,
                              const Eigen::Vector2d& goal_world, const PlannerReportOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  PlannerReport r;
  r.lambda = o.lambda;
  verify::CertifyRequest q;
  q.map = &g;
  q.safe_set = &set;
  q.normalization = normalization;
  q.center_point_world = goal_world;
  q.certify_local_constants = true;
  q.local_constants.lambda = o.lambda;
  q.local_constants.regions.raster = 0;    // no figure
  q.coverage.polygon_when_proved = false;  // the proved coverage is enough
  const verify::Certificate c = verify::Certify(q);
  r.verdict = verify::VerdictName(c.verdict);
  r.radius = c.clearance.lower_bound;
  if (c.coverage) r.coverage = c.coverage->value;
  if (c.coverage && c.coverage->proved) {
    r.coverage_lower = c.coverage->proved->lower;
    r.coverage_upper = c.coverage->proved->upper;
  }
  if (auto b = g.structural_bounds()) {
    r.structural_mu = b->mu;
    r.structural_nu = b->nu;
    r.kappa_structural = b->nu / b->mu;
  }
  if (c.local_constants) {
    const verify::LocalConstantsResult& l = *c.local_constants;
    r.constants_method = l.proved ? "certified" : "unproved";
    r.regions = l.regions_x_prime;
    r.sigma_min = l.sigma_min.lower_bound;
    r.sigma_max = l.sigma_max.upper_bound;
    r.sigma_max_hull = l.sigma_max_hull.upper_bound;
    r.kappa_local = l.kappa_upper;
    r.kappa_local_attained = l.kappa_lower;
    r.kappa_x_prime = r.sigma_min > 0 ? r.sigma_max / r.sigma_min : 0;
    r.velocity_bound_world = l.velocity.upper_bound_world;
    r.velocity_attained_world = l.velocity.attained_world;
    r.velocity_bound_structural_world = l.velocity.paper_bound_world;
  }
  if (c.verdict == verify::Verdict::kCertified && r.radius > 0)
    r.paths = MeasurePathQuality(g, set, normalization, c.center, r.radius, o.paths);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

std::string PlannerReportJson(const PlannerReport& r, int indent) {
  json j;
  j["schema"] = "diffeocert.planner-report/1";
  j["verdict"] = r.verdict;
  j["radius"] = r.radius;
  j["coverage"] = r.coverage;
  j["coverage_proved"] = {{"lower", r.coverage_lower}, {"upper", r.coverage_upper}};
  j["local_constants"] = {{"method", r.constants_method},
                          {"regions", r.regions},
                          {"sigma_min", r.sigma_min},
                          {"sigma_max", r.sigma_max},
                          {"sigma_max_hull", r.sigma_max_hull},
                          {"kappa", r.kappa_local},
                          {"kappa_attained", r.kappa_local_attained},
                          {"kappa_x_prime", r.kappa_x_prime},
                          {"velocity_bound_world", r.velocity_bound_world},
                          {"velocity_attained_world", r.velocity_attained_world},
                          {"lambda", r.lambda}};
  j["structural"] = {{"mu", r.structural_mu},
                     {"nu", r.structural_nu},
                     {"kappa", r.kappa_structural},
                     {"velocity_bound_world", r.velocity_bound_structural_world}};
  const PathQuality& p = r.paths;
  j["path_quality"] = {
      {"candidates", p.candidates},
      {"points", p.points},
      {"pairs", p.pairs},
      {"length_ratio", {{"median", p.length_ratio_median}, {"p95", p.length_ratio_p95}, {"max", p.length_ratio_max}}},
      {"speed_ratio", {{"median", p.speed_ratio_median}, {"p95", p.speed_ratio_p95}, {"max", p.speed_ratio_max}}},
      {"max_inverse_residual", p.max_inverse_residual},
      {"seconds", p.seconds}};
  j["seconds"] = r.seconds;
  return j.dump(indent);
}

PlannerReport PlannerReportFromJson(const std::string& text, const std::string& source) {
  PlannerReport r;
  try {
    const json j = json::parse(text);
    if (j.at("schema").get<std::string>() != "diffeocert.planner-report/1")
      ThrowDataError(source + ": not a planner report (schema)");
    r.verdict = j.at("verdict").get<std::string>();
    r.radius = j.at("radius").get<double>();
    r.coverage = j.at("coverage").get<double>();
    if (j.contains("coverage_proved")) {  // reports written before it had none
      r.coverage_lower = j.at("coverage_proved").at("lower").get<double>();
      r.coverage_upper = j.at("coverage_proved").at("upper").get<double>();
    }
    const json& l = j.at("local_constants");
    r.constants_method = l.at("method").get<std::string>();
    r.regions = l.at("regions").get<int64_t>();
    r.sigma_min = l.at("sigma_min").get<double>();
    r.sigma_max = l.at("sigma_max").get<double>();
    r.sigma_max_hull = l.at("sigma_max_hull").get<double>();
    r.kappa_local = l.at("kappa").get<double>();
    r.kappa_local_attained = l.at("kappa_attained").get<double>();
    r.kappa_x_prime = l.at("kappa_x_prime").get<double>();
    r.velocity_bound_world = l.at("velocity_bound_world").get<double>();
    r.velocity_attained_world = l.at("velocity_attained_world").get<double>();
    r.lambda = l.at("lambda").get<double>();
    const json& s = j.at("structural");
    r.structural_mu = s.at("mu").get<double>();
    r.structural_nu = s.at("nu").get<double>();
    r.kappa_structural = s.at("kappa").get<double>();
    r.velocity_bound_structural_world = s.at("velocity_bound_world").get<double>();
    const json& p = j.at("path_quality");
    PathQuality& q = r.paths;
    q.candidates = p.at("candidates").get<int>();
    q.points = p.at("points").get<int>();
    q.pairs = p.at("pairs").get<int>();
    q.length_ratio_median = p.at("length_ratio").at("median").get<double>();
    q.length_ratio_p95 = p.at("length_ratio").at("p95").get<double>();
    q.length_ratio_max = p.at("length_ratio").at("max").get<double>();
    q.speed_ratio_median = p.at("speed_ratio").at("median").get<double>();
    q.speed_ratio_p95 = p.at("speed_ratio").at("p95").get<double>();
    q.speed_ratio_max = p.at("speed_ratio").at("max").get<double>();
    q.max_inverse_residual = p.at("max_inverse_residual").get<double>();
    q.seconds = p.at("seconds").get<double>();
    r.seconds = j.at("seconds").get<double>();
  } catch (const json::exception& e) {
    ThrowDataError(source + ": planner report: " + std::string(e.what()));
  }
  return r;
}

}  // namespace diffeocert::train
