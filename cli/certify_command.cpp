// diffeocert certify: the safety gate.
#include <tbb/global_control.h>

#include <cmath>
#include <iomanip>
#include <optional>
#include <iostream>

#include "cli/cli_support.h"
#include "cli/shard_support.h"
#include "geometry/safe_set.h"
#include "reports/certificate_json.h"
#include "reports/write_reports.h"
#include "src/bilipnet.h"
#include "src/error.h"
#include "src/labelled_data.h"
#include "src/load_map.h"
#include "src/safetensors.h"
#include "verify/certificate.h"

namespace diffeocert::cli {


Command AddCertifyCommand(CLI::App& root) {
  auto* app = root.add_subcommand("certify", "Prove that g maps the safe set's boundary outside the ball, or refute it");
  struct Flags {
    std::string model, safe_set, scenario, center_point, center, radius = "max", json, method = "auto";
    std::string html, junit, markdown;
    double tolerance = 1e-6;
    int threads = 0;
    bool no_search = false, no_coverage = false, no_local_bounds = false, full_search = false;
    double lambda = 1.0;
    std::optional<double> max_velocity, max_kappa, min_sigma;
    std::string data, shard;
    NormalizationFlags normalization;
  };
  auto f = std::make_shared<Flags>();
  app->add_option("--model", f->model, "BiLipNet .safetensors file, or 'shear'")->required();
  auto* ss = app->add_option("--safe-set", f->safe_set, "Safe set: WKT or GeoJSON polygon(s) with holes, world coordinates");
  auto* sc = app->add_option("--scenario", f->scenario, "Built-in scenario (corridor): polygon, normalisation, centre point")
                 ->check(CLI::IsMember({"corridor"}));
  ss->excludes(sc);
  auto* cp = app->add_option("--center-point", f->center_point, "World point X,Y whose image is the ball's centre");
  auto* cz = app->add_option("--center", f->center, "Ball centre Z1,Z2 in z-space");
  cp->excludes(cz);
  app->add_option("--radius", f->radius, "Radius to certify, or 'max' for the largest provable one")->capture_default_str();
  app->add_option("--tolerance", f->tolerance, "Branch-and-bound relative gap")->capture_default_str();
  app->add_option("--method", f->method, "auto | exact | branch-and-bound | search (falsification only)")
      ->check(CLI::IsMember({"auto", "exact", "branch-and-bound", "search"}))->capture_default_str();
  app->add_option("--threads", f->threads, "Worker threads (default: all cores)");
  app->add_flag("--no-search", f->no_search, "Skip the worst-case search (by default a cheap cross-check of the proof)");
  app->add_flag("--full-search", f->full_search, "Run the full NLopt/Ipopt worst-case search beside the proof (costs more than the proof)");
  app->add_flag("--no-coverage", f->no_coverage, "Skip measuring area(X') / area(X_safe)");
  app->add_flag("--no-local-bounds", f->no_local_bounds,
                "Skip the certified local constants (S3-S6: Lipschitz, velocity, stability, barrier)");
  app->add_option("--max-velocity", f->max_velocity,
                  "Gate: fail unless sup |f| over X' <= V (world units per second, at --lambda)");
  app->add_option("--max-kappa", f->max_kappa, "Gate: fail unless the stability constant kappa = M_hull / m <= K");
  app->add_option("--min-sigma", f->min_sigma, "Gate: fail unless min sigma_min(G) over X' >= S");
  app->add_option("--lambda", f->lambda, "Planner rate lambda for the velocity and barrier statements")->capture_default_str();
  app->add_option("--data", f->data, "Labelled points (CSV x,y,label[,cost] or the reference .mat) to check against X'");
  app->add_option("--json", f->json, "Write the certificate JSON here (default: stdout)");
  app->add_option("--shard", f->shard, "Prove shard K of N of the boundary edges and write a partial certificate (merge with `diffeocert merge`)");
  app->add_option("--html", f->html, "Write an HTML report with figures");
  app->add_option("--junit", f->junit, "Write a JUnit XML report (one test case per property)");
  app->add_option("--markdown", f->markdown, "Write a Markdown summary (e.g. $GITHUB_STEP_SUMMARY)");
  f->normalization.Add(app);
  return {app, [=]() {
            std::unique_ptr<tbb::global_control> threads;
            if (f->threads > 0)
              threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, f->threads);
            if (f->safe_set.empty() && f->scenario.empty())
              ThrowUsageError("certify needs --safe-set FILE or --scenario corridor");
            const std::optional<verify::EdgeShard> shard =
                f->shard.empty() ? std::nullopt : std::optional<verify::EdgeShard>(ParseShard(f->shard));
            const auto map = LoadMap(f->model);
            const bool corridor = f->scenario == "corridor";
            const geometry::SafeSet safe_set =
                corridor ? geometry::SafeSet::Corridor() : geometry::SafeSet::ReadFile(f->safe_set);
            const Normalization fallback =
                corridor ? geometry::CorridorScenario::ModelNormalization() : Normalization::Identity(2);
            verify::CertifyRequest q;
            q.map = map.get();
            q.safe_set = &safe_set;
            q.normalization = f->normalization.Resolve(2, fallback);
            if (!f->center.empty()) q.center = ParsePoint2(f->center, "--center");
            else if (!f->center_point.empty()) q.center_point_world = ParsePoint2(f->center_point, "--center-point");
            else if (corridor) q.center_point_world = geometry::CorridorScenario::TrainingGoal();
            else ThrowUsageError("certify needs --center-point X,Y or --center Z1,Z2");
            if (f->radius != "max") {
              const std::vector<double> r = ParseNumberList(f->radius, "--radius");
              if (r.size() != 1 || !(r[0] >= 0)) ThrowUsageError("--radius: expected a number >= 0 or 'max'");
              q.radius = r[0];
            }
            if (!(f->tolerance > 0 && f->tolerance < 1)) ThrowUsageError("--tolerance must be in (0, 1)");
            q.clearance.branch_and_bound.tolerance = f->tolerance;
            q.clearance.run_search = !f->no_search;
            if (f->full_search && f->no_search) ThrowUsageError("--full-search and --no-search exclude each other");
            q.clearance.full_search = f->full_search;
            q.clearance.method = f->method == "exact"              ? verify::ClearanceMethod::kExact
                                 : f->method == "branch-and-bound" ? verify::ClearanceMethod::kBranchAndBound
                                 : f->method == "search"           ? verify::ClearanceMethod::kSearch
                                                                   : verify::ClearanceMethod::kAuto;
            q.measure_coverage = !f->no_coverage;
            q.certify_local_constants = !f->no_local_bounds;
            if (!(f->lambda > 0 && std::isfinite(f->lambda))) ThrowUsageError("--lambda must be a finite number > 0");
            q.local_constants.lambda = f->lambda;
            q.gates.max_velocity_world = f->max_velocity;
            q.gates.max_kappa = f->max_kappa;
            q.gates.min_sigma = f->min_sigma;
            for (const auto& [flag, v] : {std::pair{"--max-velocity", f->max_velocity},
                                          std::pair{"--max-kappa", f->max_kappa}, std::pair{"--min-sigma", f->min_sigma}})
              if (v && !(*v > 0 && std::isfinite(*v))) ThrowUsageError(std::string(flag) + " must be a finite number > 0");
            if (q.gates.any() && f->no_local_bounds)
              ThrowUsageError("--max-velocity, --max-kappa and --min-sigma need the local constants: drop --no-local-bounds");
            std::optional<LabelledData> data;
            if (!f->data.empty()) {
              data = ReadLabelledData(f->data);
              q.data = &*data;
            }
            reports::InputDescription in;
            in.model_path = f->model;
            in.model_sha256 = f->model == "shear" ? "" : Sha256Hex(ReadFileToString(f->model));
            in.architecture = ArchitectureJson(*map);
            in.safe_set_source = corridor ? "scenario:corridor" : f->safe_set;
            in.safe_set_wkt = safe_set.ToWkt();
            in.safe_set_sha256 = Sha256Hex(in.safe_set_wkt);
            in.safe_set_area = safe_set.Area();
            in.normalization = {{"scale", ToJson(q.normalization.scale)}, {"offset", ToJson(q.normalization.offset)}};
            if (shard) {
              if (!f->html.empty() || !f->junit.empty() || !f->markdown.empty())
                ThrowUsageError("--shard writes a partial certificate; reports come from `diffeocert merge`");
              const std::string data_sha = f->data.empty() ? "" : Sha256Hex(ReadFileToString(f->data));
              return WriteCertifyShard(q, *shard, in, RequestToJson(q, f->data, data_sha), f->json);
            }
            const verify::Certificate cert = verify::Certify(q);

            const nlohmann::json j = reports::CertificateToJson(cert, in);
            reports::WriteReports(j, reports::ReportPaths{f->json.empty() ? "-" : f->json, f->html, f->junit, f->markdown});
            std::cerr << "diffeocert certify: " << verify::VerdictName(cert.verdict) << " at radius "
                      << std::setprecision(10) << cert.radius << " (" << cert.explanation << ")\n";
            return verify::ExitCodeFor(cert.verdict);
          }};
}

}  // namespace diffeocert::cli
