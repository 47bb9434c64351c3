// diffeocert plan: trajectories of the natural gradient flow, x(t) = g^{-1}(z(t)).
#include <iostream>

#include "cli/cli_support.h"
#include "geometry/safe_set.h"
#include "src/error.h"
#include "src/load_map.h"
#include "src/planner.h"

namespace diffeocert::cli {

Command AddPlanCommand(CLI::App& root) {
  auto* app = root.add_subcommand("plan", "Trajectory from a start to a goal: straight in z-space, pulled back by g^{-1}");
  struct Flags {
    std::string model, scenario, safe_set, start, goal, json;
    PlanOptions options;
    NormalizationFlags normalization;
  };
  auto f = std::make_shared<Flags>();
  app->add_option("--model", f->model, "BiLipNet .safetensors file, or 'shear'")->required();
  app->add_option("--scenario", f->scenario, "corridor: its normalisation, and a safety check of the path")
      ->check(CLI::IsMember({"corridor"}));
  app->add_option("--safe-set", f->safe_set, "Safe set to check the sampled path against (WKT / GeoJSON)");
  app->add_option("--start", f->start, "Start X,Y (world)")->required();
  app->add_option("--goal", f->goal, "Goal X,Y (world)")->required();
  app->add_option("--lambda", f->options.lambda, "Rate lambda of zdot = lambda (z* - z)")->capture_default_str();
  app->add_option("--t-final", f->options.t_final, "Final time (s)")->capture_default_str();
  app->add_option("--samples", f->options.samples, "Time samples")->capture_default_str();
  app->add_option("--json", f->json, "Output file (default: stdout)");
  f->normalization.Add(app);
  return {app, [=]() {
            CheckOutputsAreNotInputs({{"--model", f->model}, {"--safe-set", f->safe_set}}, {{"--json", f->json}});
            if (!(f->options.lambda > 0) || !(f->options.t_final > 0) || f->options.samples < 2)
              ThrowUsageError("plan: need --lambda > 0, --t-final > 0 and --samples >= 2");
            const auto map = LoadMap(f->model);
            Normalization fallback = Normalization::Identity(2);
            std::optional<geometry::SafeSet> set;
            if (f->scenario == "corridor") {
              fallback = geometry::CorridorScenario::ModelNormalization();
              set = geometry::SafeSet::Corridor();
            }
            if (!f->safe_set.empty()) set = geometry::SafeSet::ReadFile(f->safe_set);
            const Normalization n = f->normalization.Resolve(2, fallback);
            const Trajectory tr = PlanTrajectory(*map, n, ParsePoint2(f->start, "--start"),
                                                 ParsePoint2(f->goal, "--goal"), f->options);
            nlohmann::json out;
            out["t"] = std::vector<double>(tr.t.data(), tr.t.data() + tr.t.size());
            out["x_world"] = PointsToJson(tr.x_world);
            out["z"] = PointsToJson(tr.z);
            out["velocity_world"] = PointsToJson(tr.velocity_world);
            out["max_inverse_residual"] = tr.max_inverse_residual;
            out["max_pushforward_residual"] = tr.max_pushforward_residual;
            int outside = 0;
            if (set) {
              for (Eigen::Index k = 0; k < tr.x_world.cols(); ++k)
                outside += set->Locate(tr.x_world.col(k)) != geometry::Location::kInside;
              out["samples_outside_safe_set"] = outside;
            }
            WriteJson(out, f->json);
            return 0;
          }};
}

}  // namespace diffeocert::cli
