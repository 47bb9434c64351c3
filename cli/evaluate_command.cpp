// diffeocert evaluate: what a user needs to pick a trained planner (the
// planner report of train/planner_report.h) for any model file; the flags
// become an api::EvaluateJob (api/evaluate_job.h).
#include <iostream>

#include "cli/cli_support.h"
#include <diffeocert/api/evaluate_job.h>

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
            api::EvaluateJob job;
            job.model = f->model;
            job.scenario = f->scenario;
            job.safe_set = f->safe_set;
            job.center_point = f->center_point;
            job.lambda = f->lambda;
            job.input_scale = f->normalization.scale;
            job.input_offset = f->normalization.offset;
            job.on_note = [](const std::string& note) { std::cerr << "diffeocert evaluate: note: " << note << "\n"; };
            WriteJson(api::RunEvaluateJob(job).json, f->json);
            return 0;
          }};
}

}  // namespace diffeocert::cli
