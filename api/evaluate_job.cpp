// The evaluate job (api/evaluate_job.h). The normalisation and the goal come
// from the flags, else from the model's metadata (its training configuration,
// read by the resolver every command shares: api/model_normalization.h), else
// from the corridor scenario; the safe set is eroded by the model's robot
// radius, as certify erodes it.
#include <diffeocert/api/evaluate_job.h>

#include <cmath>
#include <cstdio>
#include <optional>
#include <vector>

#include <diffeocert/api/model_normalization.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/parse_number.h>
#include <diffeocert/train/own_map.h>

namespace diffeocert::api {

bool EvaluateJob::IsValid(std::string* error) const {
  auto fail = [error](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (!scenario.empty() && scenario != "corridor")
    return fail("evaluate: --scenario: unknown scenario \"" + scenario + "\" (known: corridor)");
  if (!scenario.empty() && !safe_set.empty()) return fail("evaluate: --safe-set excludes --scenario");
  if (scenario.empty() && safe_set.empty()) return fail("evaluate: give --scenario or --safe-set");
  if (!(lambda > 0 && std::isfinite(lambda)))
    return fail("evaluate: --lambda must be a finite number > 0, got " + FormatDouble(lambda));
  return true;
}

ResolvedEvaluate ResolveEvaluate(const EvaluateJob& job) {
  std::string why;
  if (!job.IsValid(&why)) ThrowUsageError(why);
  ResolvedEvaluate r;
  r.net = BiLipNet::Load(job.model);
  const bool corridor = job.scenario == "corridor";
  // The model's metadata over the scenario's defaults, read as every command reads it.
  const ModelHints hints = ReadMapHints(*r.net, job.model);
  const Normalization fallback =
      corridor ? geometry::CorridorScenario::ModelNormalization() : Normalization::Identity(2);
  std::optional<Eigen::Vector2d> goal;
  if (corridor) goal = Eigen::Vector2d(geometry::CorridorScenario::TrainingGoal());
  if (hints.goal_world) goal = hints.goal_world;
  r.robot_radius = hints.robot_radius.value_or(0.0);
  if (!job.center_point.empty()) {
    const std::vector<double> v = ParseNumberList(job.center_point, "--center-point");
    if (v.size() != 2) ThrowUsageError("--center-point: expected two numbers X,Y");
    goal = Eigen::Vector2d(v[0], v[1]);
  }
  if (!goal) ThrowUsageError("evaluate: the model carries no training goal; give --center-point");
  r.goal_world = *goal;
  r.normalization =
      ResolveModelNormalization(job.input_scale, job.input_offset, *r.net, job.model, fallback).normalization;
  const geometry::SafeSet map = corridor ? geometry::SafeSet::Corridor() : geometry::SafeSet::ReadFile(job.safe_set);
  r.set = train::SafeSetForRobot(map, r.robot_radius);
  if (r.robot_radius > 0 && job.on_note)
    job.on_note("robot radius " + FormatDouble(r.robot_radius) +
                " taken from the model (model metadata robot_radius): the safe set is eroded by it");
  r.options.lambda = job.lambda;
  return r;
}

train::PlannerReport RunEvaluate(const ResolvedEvaluate& r) {
  return train::EvaluatePlanner(*r.net, *r.set, r.normalization, r.goal_world, r.options);
}

EvaluateOutcome FinishEvaluate(const train::PlannerReport& report) {
  EvaluateOutcome out;
  out.report = report;
  out.json = nlohmann::json::parse(train::PlannerReportJson(report));
  char line[256];
  std::snprintf(line, sizeof line, "%s at r = %.6g, coverage %.4f; kappa = M_hull / m %.3g, velocity bound %.3g (%s)",
                report.verdict.c_str(), report.radius, report.coverage, report.kappa_local, report.velocity_bound_world,
                report.constants_method.c_str());
  out.summary = line;
  return out;
}

EvaluateOutcome RunEvaluateJob(const EvaluateJob& job) { return FinishEvaluate(RunEvaluate(ResolveEvaluate(job))); }

}  // namespace diffeocert::api
