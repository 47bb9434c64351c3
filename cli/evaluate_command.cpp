// diffeocert evaluate: what a user needs to pick a trained planner (the
// planner report of train/planner_report.h) for any model file.
#include <iostream>

#include "cli/cli_support.h"
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/parse_number.h>
#include <diffeocert/src/safetensors.h>
#include <diffeocert/train/config.h>
#include <diffeocert/train/own_map.h>
#include <diffeocert/train/planner_report.h>

namespace diffeocert::cli {

Command AddEvaluateCommand(CLI::App& root) {
  auto* app = root.add_subcommand("evaluate",
                                  "Planner report: certified coverage, local constants, velocity bound, path quality");
  struct Flags {
    std::string model, scenario, safe_set, center_point, json;
    double lambda = 1.0;
    NormalizationFlags normalization;
  };
  auto f = std::make_shared<Flags>();
  app->add_option("--model", f->model, "BiLipNet .safetensors file")->required();
  auto* sc =
      app->add_option("--scenario", f->scenario, "Built-in scenario (corridor)")->check(CLI::IsMember({"corridor"}));
  app->add_option("--safe-set", f->safe_set, "Safe set (WKT / GeoJSON)")->excludes(sc);
  app->add_option("--center-point", f->center_point,
                  "World point whose image is the ball's centre (default: the training goal in the model's metadata)");
  app->add_option("--lambda", f->lambda, "Planner rate for the velocity bound")->check(CLI::PositiveNumber);
  app->add_option("--json", f->json, "Output file (default: stdout)");
  f->normalization.Add(app);
  return {app, [=]() {
            if (f->scenario.empty() && f->safe_set.empty()) ThrowUsageError("evaluate: give --scenario or --safe-set");
            const auto net = BiLipNet::Load(f->model);
            // Normalisation and goal: flags, else the training configuration the model carries.
            Normalization fallback = f->scenario == "corridor" ? geometry::CorridorScenario::ModelNormalization()
                                                               : Normalization::Identity(2);
            Eigen::Vector2d goal = f->scenario == "corridor"
                                       ? Eigen::Vector2d(geometry::CorridorScenario::TrainingGoal())
                                       : Eigen::Vector2d(0, 0);
            bool have_goal = f->scenario == "corridor";
            double robot_radius = 0;  // the model's footprint (train --robot-radius), as certify takes it
            const auto meta = net->params().metadata.find("diffeocert_train_config");
            if (meta != net->params().metadata.end()) {
              const train::TrainConfig c = train::TrainConfigFromJson(meta->second, f->model + ": metadata");
              fallback = c.normalization;
              goal = c.goal_world;
              have_goal = true;
              robot_radius = c.robot_radius;
            }
            if (!f->center_point.empty()) {
              goal = ParsePoint2(f->center_point, "--center-point");
              have_goal = true;
            }
            if (!have_goal) ThrowUsageError("evaluate: the model carries no training goal; give --center-point");
            const Normalization norm = f->normalization.Resolve(2, fallback);
            const geometry::SafeSet map =
                f->scenario == "corridor" ? geometry::SafeSet::Corridor() : geometry::SafeSet::ReadFile(f->safe_set);
            const geometry::SafeSet set = train::SafeSetForRobot(map, robot_radius);
            if (robot_radius > 0)
              std::cerr << "diffeocert evaluate: note: robot radius " << FormatDouble(robot_radius)
                        << " taken from the model (model metadata robot_radius): the safe set is eroded by it\n";
            train::PlannerReportOptions o;
            o.lambda = f->lambda;
            const train::PlannerReport r = train::EvaluatePlanner(*net, set, norm, goal, o);
            WriteJson(nlohmann::json::parse(train::PlannerReportJson(r)), f->json);
            return 0;
          }};
}

}  // namespace diffeocert::cli
