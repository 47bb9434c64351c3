// diffeocert plan: flags -> api::PlanJob (api/plan_job.h), and the outcome
// to --json/--csv/--svg; and the CLI side of `merge` for partial plans
// (api/plan_merge.h).
//
// With --certificate the model, normalisation, centre and radius come from a
// certified certificate; every start and goal must lie in X' (checked with
// the rounding bounded) and the trajectories are then safe by Thm 1
// ("safe_by": "certificate"). Without one, every sample is checked against
// the safe set (when one is given) and the first sample outside it fails the
// run (exit 1).
#include <tbb/global_control.h>

#include <cmath>
#include <iostream>
#include <memory>

#include "cli/cli_support.h"
#include "cli/plan_cli.h"
#include "cli/shard_support.h"
#include <diffeocert/api/plan_job.h>
#include <diffeocert/api/plan_merge.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/file_io.h>

namespace diffeocert::cli {

namespace {

// The flags beside the job: where the outputs go, threads, the shard.
struct PlanFlags {
  api::PlanJob job;
  NormalizationFlags normalization;
  int threads = 0;
  std::string shard;  // "K/N" or empty
  std::string json, csv, svg;
};

void Note(const std::string& line) { std::cerr << "diffeocert plan: " << line << "\n"; }

}  // namespace

// The outcome's files in the order plan always wrote them: CSV, SVG, JSON.
int WritePlanOutcome(const api::PlanOutcome& outcome, const std::string& json, const std::string& csv,
                     const std::string& svg) {
  for (const std::string& w : outcome.warnings) std::cerr << "diffeocert: plan: " << w << "\n";
  if (!csv.empty()) WriteFileAtomically(csv, outcome.csv);
  if (!svg.empty()) WriteFileAtomically(svg, outcome.svg);
  WriteJson(outcome.plan, json);
  return outcome.exit_code;
}

void AddPlanMergeOptions(CLI::App* merge, PlanMergeFlags* f) {
  merge->add_option("--csv", f->csv, "Partial plans: write the trajectories as CSV rows pair,t,x,y (as plan --csv)");
  merge->add_option("--svg", f->svg, "Partial plans: write the figure (as plan --svg)");
  merge->add_option("--certificate", f->inputs.certificate,
                    "Partial plans: the certificate, where the parts' path does not reach it (checked by SHA-256)");
  merge->add_option("--starts", f->inputs.starts,
                    "Partial plans: the starts file, where the parts' path does not reach it (checked)");
  merge->add_option("--goals", f->inputs.goals,
                    "Partial plans: the goals file, where the parts' path does not reach it (checked)");
}

int MergePlanParts(const std::vector<std::string>& paths, const std::string& json, bool reproducible,
                   const PlanMergeFlags& flags) {
  const api::PlanParts parts = api::ReadPlanParts(paths, flags.inputs, reproducible);
  const api::PlanJob& f = parts.job;
  CheckOutputsAreNotInputs({{"--model", f.model},
                            {"--safe-set", f.safe_set},
                            {"--certificate", f.certificate},
                            {"--starts", f.starts},
                            {"--goals", f.goals}},
                           {{"--json", json}, {"--csv", flags.csv}, {"--svg", flags.svg}});
  const api::PlanOutcome outcome = api::MergePlanParts(parts, {!flags.csv.empty(), !flags.svg.empty()});
  const int code = WritePlanOutcome(outcome, json, flags.csv, flags.svg);
  std::cerr << "diffeocert merge: " << parts.parts.size() << " shards, "
            << outcome.plan["summary"]["pairs"].get<size_t>() << " pairs merged\n";
  return code;
}

Command AddPlanCommand(CLI::App& root) {
  auto* app = root.add_subcommand(
      "plan", "Trajectories x(t) = g^{-1}(z(t)) from starts to goals: safe by a certificate, or checked by samples");
  auto f = std::make_shared<PlanFlags>();
  app->add_option("--certificate", f->job.certificate,
                  "Certificate JSON from `certify`: model (SHA-256 checked), normalisation, centre and radius of X'");
  app->add_option("--model", f->job.model,
                  "BiLipNet .safetensors file, or 'shear' (default with --certificate: its model)");
  auto* sc = app->add_option("--scenario", f->job.scenario, "corridor: its normalisation and safe set")
                 ->check(CLI::IsMember({"corridor"}));
  app->add_option("--safe-set", f->job.safe_set, "Safe set to check the samples against (WKT / GeoJSON)")->excludes(sc);
  auto* st = app->add_option("--start", f->job.start, "Start X,Y (world)");
  auto* gl = app->add_option("--goal", f->job.goal, "Goal X,Y (world)");
  app->add_option("--starts", f->job.starts,
                  "Starts file (JSON {\"points\": ...} or CSV x,y): every start to every goal")
      ->excludes(st);
  app->add_option("--goals", f->job.goals, "Goals file (as --starts)")->excludes(gl);
  app->add_option("--goal-path", f->job.goal_path, "Moving goal (Thm 2): CSV t,x,y samples, linear in between")
      ->excludes(gl);
  app->add_option("--goal-speed-bound", f->job.goal_speed_bound,
                  "Speed bound b of the moving goal (world units/s; default: the path's own)");
  app->add_option("--center", f->job.center,
                  "Centre Z1,Z2 of X' without a certificate (figures, --compare-gradient-flow)");
  app->add_option("--radius", f->job.radius, "Radius of X' without a certificate");
  app->add_option("--flow", f->job.flow, "natural-gradient (Thm 1) or finite-time (S8)")
      ->check(CLI::IsMember({"natural-gradient", "finite-time"}))
      ->capture_default_str();
  auto* lambda =
      app->add_option("--lambda", f->job.options.lambda, "Rate lambda (default with --certificate: its lambda)")
          ->capture_default_str();
  auto* t_final = app->add_option("--t-final", f->job.options.t_final,
                                  "Final time (s; default 10 / lambda: the same decay e^-10 at any rate)");
  app->add_option("--samples", f->job.options.samples, "Time samples in [0, t-final]")->capture_default_str();
  app->add_option("--arrival-tolerance", f->job.options.arrival_tolerance,
                  "Arrival: |x(t) - x*| <= this (world units) from then on")
      ->capture_default_str();
  app->add_option("--path-chord", f->job.options.path_chord_relative,
                  "Path length: bisect chords longer than this share of the path (refined polyline)")
      ->capture_default_str();
  app->add_flag("--cold-inverse", f->job.cold_inverse,
                "Invert every sample from scratch (no warm start; for comparison)");
  app->add_flag("--closed-loop", f->job.closed_loop,
                "Also integrate xdot = f(x, x*) (Dormand-Prince 5(4)) and report its deviation from the analytic path; "
                "with a sphere-world certificate, the navigation-function feedback, its arrival and its samples");
  app->add_option("--navigation-exponent", f->job.navigation_exponent,
                  "Sphere world, --closed-loop: the navigation function's exponent k (convergence needs k large "
                  "enough for the world; forward invariance holds for every k >= 1)")
      ->capture_default_str();
  app->add_option("--integration-tolerance", f->job.integration.absolute_tolerance,
                  "Closed loop: absolute (= relative) error tolerance per step")
      ->capture_default_str();
  app->add_flag("--skip-outside", f->job.skip_outside,
                "With --certificate: drop starts/goals outside X' (each named on stderr) instead of refusing");
  app->add_flag("--compare-gradient-flow", f->job.compare_gradient_flow,
                "Also integrate the gradient flow -lambda grad V and search X' for where it points outward (S9)");
  auto* speed_limit =
      app->add_option("--speed-limit", f->job.speed_limit,
                      "The robot's top speed V (world units/s): the same paths, re-timed on the flow scaled by "
                      "min(1, V / |f|) (at most V, the flow's own speed where it is slower); fixed goals, no shards");
  AddThreadsOption(app, &f->threads, "Worker threads, 1 to 1024 (default: all cores)");
  app->add_option("--json", f->json, "Output file (default: stdout)");
  app->add_option("--csv", f->csv, "Trajectories as CSV rows pair,t,x,y");
  app->add_option("--svg", f->svg, "Figure: safe set, X' boundary, trajectories, starts and goals");
  app->add_option("--svg-max-trajectories", f->job.svg_max_trajectories, "Trajectories drawn at most (evenly spread)")
      ->capture_default_str();
  f->normalization.Add(app);
  app->add_option("--shard", f->shard,
                  "Plan only shard K of N of the start x goal pairs (their blocks, round robin) and write a partial "
                  "plan to --json; `diffeocert merge` joins the N parts into this command's output");
  app->add_flag("--reproducible", f->job.reproducible, "Leave out wall times (the same inputs give the same bytes)");
  return {app, [=]() {
            CheckOutputsAreNotInputs({{"--model", f->job.model},
                                      {"--safe-set", f->job.safe_set},
                                      {"--certificate", f->job.certificate},
                                      {"--starts", f->job.starts},
                                      {"--goals", f->job.goals},
                                      {"--goal-path", f->job.goal_path}},
                                     {{"--json", f->json}, {"--csv", f->csv}, {"--svg", f->svg}});
            std::unique_ptr<tbb::global_control> threads;
            if (f->threads > 0)
              threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, f->threads);
            api::PlanJob& job = f->job;
            job.input_scale = f->normalization.scale;
            job.input_offset = f->normalization.offset;
            job.on_note = Note;
            api::ApplyPlanDefaults(&job, lambda->count() > 0, t_final->count() > 0);
            if (speed_limit->count() > 0 && !(job.speed_limit > 0 && std::isfinite(job.speed_limit)))
              ThrowUsageError("plan: --speed-limit must be a finite number > 0 (world units per second)");
            if (!f->shard.empty()) {
              const verify::EdgeShard shard = ParseShard(f->shard);
              if (!f->csv.empty() || !f->svg.empty())
                ThrowUsageError("plan --shard writes a partial plan to --json; give --csv/--svg to `diffeocert merge`");
              const api::PlanShardOutcome part = api::RunPlanShard(job, shard);
              WriteJson(part.part, f->json);
              std::cerr << "diffeocert plan: shard " << shard.index << "/" << shard.count << " written ("
                        << part.shard_pairs << " of " << part.pairs
                        << " pairs; merge every shard with `diffeocert merge`)\n";
              return 0;
            }
            return WritePlanOutcome(api::RunPlanJob(job, {!f->csv.empty(), !f->svg.empty()}), f->json, f->csv, f->svg);
          }};
}

}  // namespace diffeocert::cli
