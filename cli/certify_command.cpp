// diffeocert certify: the safety gate. Flags and the property file are merged
// here (flags win); the work is api::RunCertify, shared with the Python module.
#include <unistd.h>

#include <cmath>
#include <iostream>
#include <optional>

#include "cli/cli_support.h"
#include "cli/progress_reporter.h"
#include "cli/shard_support.h"
#include <diffeocert/api/certify_job.h>
#include <diffeocert/api/property_file.h>
#include <diffeocert/reports/write_reports.h>
#include <diffeocert/src/error.h>
#include <diffeocert/verify/methods.h>

namespace diffeocert::cli {

Command AddCertifyCommand(CLI::App& root) {
  auto* app =
      root.add_subcommand("certify", "Prove that g maps the safe set's boundary outside the ball, or refute it");
  struct Flags {
    std::string model, property, safe_set, scenario, center_point, center, radius = "max", json, method = "auto";
    std::string units;
    ReportFlags reports;
    bool reproducible = false;
    std::vector<std::string> goals;
    double tolerance = 1e-6;
    int threads = 0;
    bool no_search = false, no_coverage = false, no_local_bounds = false, no_figures = false, with_figures = false,
         quiet = false;
    bool no_gradient_flow = false, full_search = false;
    double goal_speed_bound = 0;
    double lambda = 1.0, max_speed = 0, robot_radius = 0;
    double min_coverage = 0, max_velocity = 0, max_kappa = 0, min_sigma = 0;
    std::string data, shard;
    NormalizationFlags normalization;
    std::string sphere_world;  // --sphere-world FILE|auto|none
  };
  auto f = std::make_shared<Flags>();
  app->add_option("--model", f->model, "BiLipNet .safetensors file, or 'shear'")->required();
  app->add_option(
      "--property", f->property,
      "Property file (.yaml/.json): safe set, normalisation, centre, radius, lambda, gates; flags override it");
  auto* ss =
      app->add_option("--safe-set", f->safe_set, "Safe set: WKT or GeoJSON polygon(s) with holes, world coordinates");
  auto* sc =
      app->add_option("--scenario", f->scenario, "Built-in scenario (corridor): polygon, normalisation, centre point")
          ->check(CLI::IsMember({"corridor"}));
  ss->excludes(sc);
  auto* cp = app->add_option("--center-point", f->center_point,
                             "World point X,Y whose image is the ball's centre (default: the model's training goal)");
  auto* cz = app->add_option("--center", f->center, "Ball centre Z1,Z2 in z-space");
  cp->excludes(cz);
  auto* radius = app->add_option("--radius", f->radius, "Radius to certify, or 'max' for the largest provable one")
                     ->capture_default_str();
  auto* tolerance =
      app->add_option("--tolerance", f->tolerance, "Branch-and-bound relative gap")->capture_default_str();
  auto* method = app->add_option("--method", f->method, verify::ClearanceMethodFlagHelp())
                     ->check(CLI::IsMember(verify::ClearanceMethodFlagNames()))
                     ->capture_default_str();
  AddThreadsOption(app, &f->threads,
                   "Worker threads, 1 to 1024 (default: all cores); the certificate does not depend on it");
  app->add_flag("--no-search", f->no_search,
                "Skip the worst-case search (by default a cheap cross-check of the proof)");
  app->add_flag("--full-search", f->full_search,
                "Run the full NLopt/Ipopt worst-case search beside the proof (costs more than the proof), and "
                "refine the gradient-flow witness (S9) with NLopt DIRECT-L and Ipopt");
  app->add_flag("--no-coverage", f->no_coverage,
                "Skip the coverage area(X') / area(X_safe) (its proved bracket and its polygon)");
  app->add_flag("--no-local-bounds", f->no_local_bounds,
                "Skip the certified local constants (S3-S6: Lipschitz, velocity, stability, barrier)");
  // The figures' data (boundary image, trajectories, leak) costs about twice
  // the proof on paper-size models; only the outputs that draw it pay for it.
  auto* no_figures =
      app->add_flag("--no-figures", f->no_figures, "Do not compute the figures' data, even for --html or --figures");
  auto* with_figures = app->add_flag(
      "--with-figures", f->with_figures,
      "Keep the figures' data (boundary image, trajectories, leak) in the certificate JSON even without --html or "
      "--figures, for a later `diffeocert report --html` (default: computed only when --html or --figures is given)");
  no_figures->excludes(with_figures);
  app->add_flag("--no-gradient-flow", f->no_gradient_flow,
                "Skip the gradient-flow search on the boundary of X' (S9, properties.gradient_flow)");
  auto* goal_speed = app->add_option("--goal-speed-bound", f->goal_speed_bound,
                                     "Moving-goal speed bound b (world units/s): adds the tracking bound of Thm 2 "
                                     "(properties.moving_goal)");
  auto* lambda = app->add_option("--lambda", f->lambda, "Planner rate lambda for the velocity and barrier statements")
                     ->capture_default_str();
  auto* max_speed = app->add_option("--max-speed", f->max_speed,
                                    "The robot's top speed V (world units/s): certify at the largest lambda whose "
                                    "certified sup |f| is <= V (excludes --lambda)");
  auto* robot_radius = app->add_option("--robot-radius", f->robot_radius,
                                       "A disk robot's radius (world units): certify in the safe set eroded by it");
  app->add_option("--sphere-world", f->sphere_world,
                  "Sphere world (docs/sphere-worlds.md): a JSON file of disks, 'auto' (a disk per hole) or 'none' "
                  "(a single ball even when the model's metadata has disks); overrides the property file");
  app->add_option("--data", f->data,
                  "Labelled points to check against X': CSV x,y,label[,cost] with label 0 or 'safe' = safe, "
                  "1 or 'unsafe' = unsafe, or the reference .mat (labels 0 = safe, 1-4 = boundary)");
  app->add_option("--goal", f->goals, "Extra goal X,Y (world) for the report's trajectories (repeatable)");
  app->add_option("--units", f->units, "Unit of world lengths for the reports (e.g. m)");
  auto* min_cov = app->add_option("--min-coverage", f->min_coverage,
                                  "Gate: fail unless area(X') / area(X_safe) >= this (decided by the proved bracket "
                                  "when the local constants run)");
  auto* max_vel = app->add_option("--max-velocity", f->max_velocity,
                                  "Gate: fail unless sup |f| over X' <= V (world units per second, at --lambda)");
  auto* max_kap =
      app->add_option("--max-kappa", f->max_kappa, "Gate: fail unless the stability constant kappa = M_hull / m <= K");
  auto* min_sig = app->add_option("--min-sigma", f->min_sigma, "Gate: fail unless min sigma_min(G) over X' >= S");
  app->add_option("--json", f->json, "Write the certificate JSON here (default: stdout)");
  app->add_option("--shard", f->shard,
                  "Prove shard K of N of the boundary edges and of the local constants' tiles, and write a partial "
                  "certificate (merge with `diffeocert merge`)");
  f->reports.Add(app);
  app->add_flag("--reproducible", f->reproducible,
                "Leave out wall times and the timestamp: the same inputs then give a byte-identical certificate");
  app->add_flag("--quiet", f->quiet, "No progress on stderr (shown only when stderr is a terminal)");
  f->normalization.Add(app);
  return {
      app, [=]() {
        api::CertifyJob job;
        job.model = f->model;
        api::PropertySpec file_spec;
        if (!f->property.empty()) {
          const api::PropertyFile pf = api::ReadPropertyFile(f->property);
          file_spec = pf.spec;
          job.property_path = pf.path;
          job.property_sha256 = pf.sha256;
        }
        // Flags given on the command line override the file.
        api::PropertySpec flags;
        if (!f->safe_set.empty()) flags.safe_set = api::SafeSetSource{api::SafeSetSource::Kind::kFile, f->safe_set};
        if (!f->scenario.empty()) flags.safe_set = api::SafeSetSource{api::SafeSetSource::Kind::kScenario, f->scenario};
        if (!f->normalization.scale.empty())
          flags.input_scale = ParseNumberList(f->normalization.scale, "--input-scale");
        if (!f->normalization.offset.empty())
          flags.input_offset = ParseNumberList(f->normalization.offset, "--input-offset");
        if (!f->center.empty()) flags.center = ParsePoint2(f->center, "--center");
        if (!f->center_point.empty()) flags.center_point = ParsePoint2(f->center_point, "--center-point");
        // options.center_source names where the centre came from: a flag, or the property file.
        if (!f->center.empty())
          job.center_given_by = "--center";
        else if (!f->center_point.empty())
          job.center_given_by = "--center-point";
        else if (file_spec.center || file_spec.center_point)
          job.center_given_by =
              "property file " + job.property_path + (file_spec.center ? " (center)" : " (center_point)");
        if (radius->count() > 0) {
          if (f->radius == "max") {
            flags.radius_max = true;
          } else {
            const std::vector<double> r = ParseNumberList(f->radius, "--radius");
            if (r.size() != 1 || !(r[0] >= 0)) ThrowUsageError("--radius: expected a number >= 0 or 'max'");
            flags.radius = r[0] + 0.0;  // -0 is 0 (it printed "certified at radius -0")
          }
        }
        if (tolerance->count() > 0) {
          if (!(f->tolerance > 0 && f->tolerance < 1)) ThrowUsageError("--tolerance must be in (0, 1)");
          flags.tolerance = f->tolerance;
        }
        if (method->count() > 0) flags.method = f->method;
        if (lambda->count() > 0) {
          if (!(f->lambda > 0 && std::isfinite(f->lambda))) ThrowUsageError("--lambda must be a finite number > 0");
          flags.lambda = f->lambda;
        }
        if (!f->sphere_world.empty())
          flags.sphere_world = api::SphereWorldSpecFromText(f->sphere_world, "--sphere-world " + f->sphere_world);
        if (robot_radius->count() > 0) {
          if (!(f->robot_radius >= 0 && std::isfinite(f->robot_radius)))
            ThrowUsageError("--robot-radius must be a finite number >= 0");
          flags.robot_radius = f->robot_radius;
        }
        if (max_speed->count() > 0) {
          if (!(f->max_speed > 0 && std::isfinite(f->max_speed)))
            ThrowUsageError("--max-speed must be a finite number > 0");
          if (lambda->count() > 0)
            ThrowUsageError("--max-speed and --lambda exclude each other: --max-speed chooses lambda");
          flags.max_speed = f->max_speed;
        }
        if (goal_speed->count() > 0) {
          if (!(f->goal_speed_bound > 0 && std::isfinite(f->goal_speed_bound)))
            ThrowUsageError("--goal-speed-bound must be a positive number");
          flags.goal_speed_bound = f->goal_speed_bound;
        }
        if (!f->data.empty()) flags.data = f->data;
        if (!f->units.empty()) flags.world_unit = f->units;
        for (const auto& g : f->goals) flags.goals.push_back(ParsePoint2(g, "--goal"));
        if (min_cov->count() > 0) {
          if (!(f->min_coverage >= 0 && f->min_coverage <= 1)) ThrowUsageError("--min-coverage must be in [0, 1]");
          flags.gates.min_coverage = f->min_coverage;
        }
        auto positive = [](CLI::Option* o, double v, std::optional<double>* out) {
          if (o->count() == 0) return;
          if (!(v > 0 && std::isfinite(v))) ThrowUsageError(o->get_name() + " must be a finite number > 0");
          *out = v;
        };
        positive(max_vel, f->max_velocity, &flags.gates.max_velocity);
        positive(max_kap, f->max_kappa, &flags.gates.max_kappa);
        positive(min_sig, f->min_sigma, &flags.gates.min_sigma);
        job.property = file_spec.MergedWith(flags);
        if (!job.property.safe_set)
          ThrowUsageError("certify needs --safe-set FILE, --scenario corridor or a property file with safe_set");
        job.threads = f->threads;
        job.run_search = !f->no_search;
        job.full_search = f->full_search;
        job.measure_coverage = !f->no_coverage;
        job.measure_local_bounds = !f->no_local_bounds;
        job.figures = !f->no_figures && (f->with_figures || f->reports.DrawsFigures());
        job.compare_gradient_flows = !f->no_gradient_flow;

        job.reproducible = f->reproducible;
        job.on_note = [](const std::string& line) { std::cerr << "diffeocert certify: " << line << "\n"; };

        // Check the output paths before the (possibly long) proof.
        const reports::ReportPaths paths = f->reports.Paths(f->json.empty() ? "-" : f->json);
        reports::CheckReportPaths(paths);
        const std::string safe_set_file =
            job.property.safe_set->kind == api::SafeSetSource::Kind::kFile ? job.property.safe_set->text : "";
        CheckOutputsAreNotInputs({{"--model", f->model},
                                  {"--property", f->property},
                                  {"--safe-set", safe_set_file},
                                  {"--data", job.property.data.value_or("")}},
                                 f->reports.Files(f->json));

        std::unique_ptr<ProgressReporter> progress;
        if (!f->quiet && isatty(STDERR_FILENO)) {
          progress = std::make_unique<ProgressReporter>(std::cerr);
          job.progress = progress->Callback();
        }
        if (!f->shard.empty()) {
          const verify::EdgeShard shard = ParseShard(f->shard);
          if (job.property.max_speed)
            ThrowUsageError("--max-speed runs the proof at two rates; it does not split over --shard (give --lambda)");
          if (f->reports.Any())
            ThrowUsageError("--shard writes a partial certificate; reports come from `diffeocert merge`");
          const int code = WriteCertifyShard(job, shard, f->json);
          if (progress) progress->Finish();
          return code;
        }
        const api::CertifyOutcome out = api::RunCertify(job);
        if (progress) progress->Finish();
        reports::WriteReports(out.certificate, paths);
        std::cerr << "diffeocert certify: " << out.summary << "\n";
        return out.exit_code;
      }};
}

}  // namespace diffeocert::cli
