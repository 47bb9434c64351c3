#include "train/planner_report.h"

#include <chrono>
#include <nlohmann/json.hpp>

#include "src/error.h"
#include "verify/certificate.h"
#include "verify/local_bounds.h"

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
  q.measure_local_bounds = false;  // measured below on a denser grid
  const verify::Certificate c = verify::Certify(q);
  r.verdict = verify::VerdictName(c.verdict);
  r.radius = c.clearance.lower_bound;
  if (c.coverage) r.coverage = c.coverage->value;
  if (auto b = g.structural_bounds()) {
    r.structural_mu = b->mu;
    r.structural_nu = b->nu;
    r.kappa_structural = b->nu / b->mu;
  }
  if (c.verdict == verify::Verdict::kCertified && r.radius > 0) {
    verify::LocalBoundsOptions lo;
    lo.grid = o.local_grid;
    lo.lambda = o.lambda;
    const verify::LocalBoundsResult l = verify::MeasureLocalBounds(g, set, normalization, c.center, r.radius, lo);
    r.constants_samples = l.samples;
    r.sigma_min = l.sigma_min;
    r.sigma_max = l.sigma_max;
    r.kappa_local = l.kappa_local;
    r.velocity_bound_world = l.velocity_bound_local;
    r.velocity_bound_structural_world = l.velocity_bound_paper;
    r.paths = MeasurePathQuality(g, set, normalization, c.center, r.radius, o.paths);
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

std::string PlannerReportJson(const PlannerReport& r, int indent) {
  json j;
  j["schema"] = "diffeocert.planner-report/1";
  j["verdict"] = r.verdict;
  j["radius"] = r.radius;
  j["coverage"] = r.coverage;
  j["local_constants"] = {{"method", r.constants_method},
                          {"samples", r.constants_samples},
                          {"sigma_min", r.sigma_min},
                          {"sigma_max", r.sigma_max},
                          {"kappa", r.kappa_local},
                          {"velocity_bound_world", r.velocity_bound_world},
                          {"lambda", r.lambda}};
  j["structural"] = {{"mu", r.structural_mu},
                     {"nu", r.structural_nu},
                     {"kappa", r.kappa_structural},
                     {"velocity_bound_world", r.velocity_bound_structural_world}};
  const PathQuality& p = r.paths;
  j["path_quality"] = {{"candidates", p.candidates},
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
    const json& l = j.at("local_constants");
    r.constants_method = l.at("method").get<std::string>();
    r.constants_samples = l.at("samples").get<int>();
    r.sigma_min = l.at("sigma_min").get<double>();
    r.sigma_max = l.at("sigma_max").get<double>();
    r.kappa_local = l.at("kappa").get<double>();
    r.velocity_bound_world = l.at("velocity_bound_world").get<double>();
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
