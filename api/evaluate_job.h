// `evaluate` as a job, shared by the CLI and the Python module: the planner
// report (train/planner_report.h) of a model in a safe set, in three stages:
//   ResolveEvaluate: the job -> model, normalisation, goal (the ball's
//                    centre), the safe set eroded by the model's robot radius,
//                    each default the model's metadata gives (read as every
//                    command reads it: api/model_normalization.h);
//   RunEvaluate:     the certificate at --radius max and the measures;
//   FinishEvaluate:  the report's JSON (schema diffeocert.planner-report/1)
//                    and a one-line summary.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/normalization.h>
#include <diffeocert/train/planner_report.h>

namespace diffeocert::api {

// As the CLI's flags give them (points and numbers as text, checked by
// ResolveEvaluate with the flags' names in messages).
struct EvaluateJob {
  std::string model;                      // a BiLipNet .safetensors file
  std::string scenario;                   // "corridor" or empty
  std::string safe_set;                   // a WKT / GeoJSON file (not with scenario)
  std::string center_point;               // "X,Y": the world point whose image is the ball's centre
  double lambda = 1.0;                    // planner rate for the velocity bound
  std::string input_scale, input_offset;  // --input-scale / --input-offset
  // Notes said while resolving (the robot radius taken from the model), one
  // line each without a prefix.
  std::function<void(const std::string&)> on_note;

  // False with a one-line message naming the flag when a value is out of
  // range or the safe set is missing (Ceres' Solver::Options::IsValid).
  bool IsValid(std::string* error) const;
};

struct ResolvedEvaluate {
  std::unique_ptr<BiLipNet> net;
  Normalization normalization = Normalization::Identity(2);
  Eigen::Vector2d goal_world = Eigen::Vector2d::Zero();
  double robot_radius = 0;               // the model's footprint (train --robot-radius), as certify takes it
  std::optional<geometry::SafeSet> set;  // eroded by robot_radius
  train::PlannerReportOptions options;
};

// Throws Error(kUsage) for an invalid job or a model without a training goal
// and no center_point, Error(kDataError / kNoInput) for bad or missing files.
ResolvedEvaluate ResolveEvaluate(const EvaluateJob& job);
train::PlannerReport RunEvaluate(const ResolvedEvaluate& resolved);

struct EvaluateOutcome {
  train::PlannerReport report;
  nlohmann::json json;  // schema diffeocert.planner-report/1
  std::string summary;  // "certified at r = 2.41, coverage 0.9312; kappa ..."
};
EvaluateOutcome FinishEvaluate(const train::PlannerReport& report);
// Resolve, run, finish.
EvaluateOutcome RunEvaluateJob(const EvaluateJob& job);

}  // namespace diffeocert::api
