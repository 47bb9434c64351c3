// diffeocert certify: the safety gate.
#include <tbb/global_control.h>

#include <cmath>
#include <ctime>
#include <iomanip>
#include <iostream>
#include <optional>

#include "cli/cli_support.h"
#include "geometry/safe_set.h"
#include "reports/certificate_json.h"
#include "reports/write_reports.h"
#include "src/bilipnet.h"
#include "src/error.h"
#include "src/labelled_data.h"
#include "src/load_map.h"
#include "src/model_metadata.h"
#include "src/parse_number.h"
#include "src/safetensors.h"
#include "verify/certificate.h"

namespace diffeocert::cli {

namespace {

std::string UtcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return buffer;
}

std::string Describe(const Normalization& n) {
  std::string s = "x_model = (";
  for (int i = 0; i < n.scale.size(); ++i) s += (i ? ", " : "") + FormatDouble(n.scale(i));
  s += ") * x_world + (";
  for (int i = 0; i < n.offset.size(); ++i) s += (i ? ", " : "") + FormatDouble(n.offset(i));
  return s + ")";
}

bool Same(const Normalization& a, const Normalization& b) { return a.scale == b.scale && a.offset == b.offset; }

}  // namespace

Command AddCertifyCommand(CLI::App& root) {
  auto* app = root.add_subcommand("certify", "Prove that g maps the safe set's boundary outside the ball, or refute it");
  struct Flags {
    std::string model, safe_set, scenario, center_point, center, radius = "max", json, method = "auto";
    std::string html, junit, markdown;
    bool markdown_append = false, reproducible = false;
    double tolerance = 1e-6;
    int threads = 0;
    bool no_search = false, no_coverage = false, no_local_bounds = false;
    double lambda = 1.0;
    std::optional<double> max_velocity, max_kappa, min_sigma;
    std::string data;
    NormalizationFlags normalization;
  };
  auto f = std::make_shared<Flags>();
  app->add_option("--model", f->model, "BiLipNet .safetensors file, or 'shear'")->required();
  auto* ss = app->add_option("--safe-set", f->safe_set, "Safe set: WKT or GeoJSON polygon(s) with holes, world coordinates");
  auto* sc = app->add_option("--scenario", f->scenario, "Built-in scenario (corridor): polygon, normalisation, centre point")
                 ->check(CLI::IsMember({"corridor"}));
  ss->excludes(sc);
  auto* cp = app->add_option("--center-point", f->center_point,
                             "World point X,Y whose image is the ball's centre (default: the model's training goal)");
  auto* cz = app->add_option("--center", f->center, "Ball centre Z1,Z2 in z-space");
  cp->excludes(cz);
  app->add_option("--radius", f->radius, "Radius to certify, or 'max' for the largest provable one")->capture_default_str();
  app->add_option("--tolerance", f->tolerance, "Branch-and-bound relative gap, in (0, 1)")->capture_default_str();
  app->add_option("--method", f->method, "auto | exact | branch-and-bound | search (falsification only)")
      ->check(CLI::IsMember({"auto", "exact", "branch-and-bound", "search"}))->capture_default_str();
  AddThreadsOption(app, &f->threads, "Worker threads, 1 to 1024 (default: all cores); the certificate does not depend on it");
  app->add_flag("--no-search", f->no_search, "Skip the NLopt/Ipopt worst-case search");
  app->add_flag("--no-coverage", f->no_coverage, "Skip measuring area(X') / area(X_safe)");
  app->add_flag("--no-local-bounds", f->no_local_bounds,
                "Skip the certified local constants (S3-S6: Lipschitz, velocity, stability, barrier)");
  app->add_option("--max-velocity", f->max_velocity,
                  "Gate: fail unless sup |f| over X' <= V (world units per second, at --lambda)");
  app->add_option("--max-kappa", f->max_kappa, "Gate: fail unless the stability constant kappa = M_hull / m <= K");
  app->add_option("--min-sigma", f->min_sigma, "Gate: fail unless min sigma_min(G) over X' >= S");
  app->add_option("--lambda", f->lambda, "Planner rate lambda for the velocity and barrier statements")->capture_default_str();
  app->add_option("--data", f->data,
                  "Labelled points to check against X': CSV x,y,label[,cost] with label 0 or 'safe' = safe, "
                  "1 or 'unsafe' = unsafe, or the reference .mat (labels 0 = safe, 1-4 = boundary)");
  app->add_option("--json", f->json, "Write the certificate JSON here (default: stdout)");
  app->add_option("--html", f->html, "Write an HTML report with figures");
  app->add_option("--junit", f->junit, "Write a JUnit XML report (one test case per property)");
  app->add_option("--markdown", f->markdown,
                  "Write a Markdown summary; appends when it is $GITHUB_STEP_SUMMARY, else replaces the file");
  app->add_flag("--markdown-append", f->markdown_append, "Append the Markdown summary to the file instead of replacing it");
  app->add_flag("--reproducible", f->reproducible,
                "Leave out wall times and the timestamp: the same inputs then give a byte-identical certificate");
  f->normalization.Add(app);
  return {app, [=]() {
            if (f->safe_set.empty() && f->scenario.empty())
              ThrowUsageError("certify needs --safe-set FILE or --scenario corridor");
            CheckOutputsAreNotInputs(
                {{"--model", f->model}, {"--safe-set", f->safe_set}, {"--data", f->data}},
                {{"--json", f->json}, {"--html", f->html}, {"--junit", f->junit}, {"--markdown", f->markdown}});
            if (!(f->tolerance > 0 && f->tolerance < 1)) ThrowUsageError("--tolerance must be in (0, 1)");
            if (!(f->lambda > 0) || !std::isfinite(f->lambda)) ThrowUsageError("--lambda must be a finite number > 0");
            std::optional<double> radius;
            if (f->radius != "max") {
              const std::vector<double> r = ParseNumberList(f->radius, "--radius");
              if (r.size() != 1 || !(r[0] >= 0)) ThrowUsageError("--radius: expected a number >= 0 or 'max'");
              radius = r[0];
            }
            std::unique_ptr<tbb::global_control> threads;
            if (f->threads > 0)
              threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, f->threads);

            const LoadedMap loaded = LoadMapWithProvenance(f->model);
            const DiffeoMap& map = *loaded.map;
            const ModelHints hints = ReadModelHints(loaded.metadata, f->model, map.dim());
            const bool corridor = f->scenario == "corridor";
            const geometry::SafeSet safe_set =
                corridor ? geometry::SafeSet::Corridor() : geometry::SafeSet::ReadFile(f->safe_set);

            // Defaults, most specific first: flags, the model's own metadata,
            // the scenario, identity. Every override is stated.
            std::vector<std::string> notes, warnings;
            Normalization base = Normalization::Identity(2);
            std::string normalization_source = "identity (no --input-scale/--input-offset, none in the model)";
            if (hints.normalization) {
              base = *hints.normalization;
              normalization_source = "model metadata";
              if (corridor && !Same(base, geometry::CorridorScenario::ModelNormalization()))
                notes.push_back("the model's normalisation (" + Describe(base) +
                                ") is used instead of the corridor scenario's");
            } else if (corridor) {
              base = geometry::CorridorScenario::ModelNormalization();
              normalization_source = "scenario corridor";
            }
            verify::CertifyRequest q;
            q.map = &map;
            q.safe_set = &safe_set;
            q.normalization = f->normalization.Resolve(2, base);
            if (!f->normalization.scale.empty() || !f->normalization.offset.empty()) {
              if (normalization_source != "identity (no --input-scale/--input-offset, none in the model)")
                notes.push_back("--input-scale/--input-offset override the " + normalization_source + " normalisation (" +
                                Describe(base) + "); using " + Describe(q.normalization));
              normalization_source = "flags";
            }
            std::string center_source;
            if (!f->center.empty()) {
              q.center = ParsePoint2(f->center, "--center");
              center_source = "--center";
            } else if (!f->center_point.empty()) {
              q.center_point_world = ParsePoint2(f->center_point, "--center-point");
              center_source = "--center-point";
              if (hints.goal_world && *hints.goal_world != *q.center_point_world)
                notes.push_back("--center-point overrides the model's training goal (" +
                                FormatDouble(hints.goal_world->x()) + ", " + FormatDouble(hints.goal_world->y()) + ")");
            } else if (hints.goal_world) {
              q.center_point_world = *hints.goal_world;
              center_source = "model metadata (training goal)";
            } else if (corridor) {
              q.center_point_world = geometry::CorridorScenario::TrainingGoal();
              center_source = "scenario corridor (training goal)";
            } else {
              ThrowUsageError("certify needs --center-point X,Y or --center Z1,Z2 (the model records no training goal)");
            }
            if (hints.box_lo && hints.box_hi) {
              const geometry::Box b = safe_set.BoundingBox();
              if ((b.lo.array() < hints.box_lo->array()).any() || (b.hi.array() > hints.box_hi->array()).any())
                warnings.push_back("the safe set's bounding box [" + FormatDouble(b.lo.x()) + ", " +
                                   FormatDouble(b.hi.x()) + "] x [" + FormatDouble(b.lo.y()) + ", " +
                                   FormatDouble(b.hi.y()) + "] extends beyond the box the model was trained on [" +
                                   FormatDouble(hints.box_lo->x()) + ", " + FormatDouble(hints.box_hi->x()) + "] x [" +
                                   FormatDouble(hints.box_lo->y()) + ", " + FormatDouble(hints.box_hi->y()) + "]");
            }
            q.radius = radius;
            q.clearance.branch_and_bound.tolerance = f->tolerance;
            q.clearance.run_search = !f->no_search;
            q.clearance.method = f->method == "exact"              ? verify::ClearanceMethod::kExact
                                 : f->method == "branch-and-bound" ? verify::ClearanceMethod::kBranchAndBound
                                 : f->method == "search"           ? verify::ClearanceMethod::kSearch
                                                                   : verify::ClearanceMethod::kAuto;
            q.measure_coverage = !f->no_coverage;
            q.certify_local_constants = !f->no_local_bounds;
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
            for (const std::string& n : notes) std::cerr << "diffeocert certify: note: " << n << "\n";
            for (const std::string& w : warnings) std::cerr << "diffeocert certify: warning: " << w << "\n";
            const verify::Certificate cert = verify::Certify(q);

            reports::InputDescription in;
            in.model_path = f->model;
            in.model_sha256 = loaded.sha256;
            in.architecture = ArchitectureJson(map);
            in.safe_set_source = corridor ? "scenario:corridor" : f->safe_set;
            in.safe_set_sha256 = Sha256Hex(safe_set.ToWkt());
            in.safe_set_area = safe_set.Area();
            in.safe_set_wkt = safe_set.ToWkt();
            in.normalization = {{"scale", ToJson(q.normalization.scale)},
                                {"offset", ToJson(q.normalization.offset)},
                                {"source", normalization_source}};
            in.options = {{"method_requested", f->method},
                          {"radius_requested", radius ? nlohmann::json(*radius) : nlohmann::json("max")},
                          {"tolerance", f->tolerance},
                          {"search", !f->no_search},
                          {"coverage", !f->no_coverage},
                          {"local_constants", !f->no_local_bounds},
                          {"lambda", f->lambda},
                          {"max_velocity", f->max_velocity ? nlohmann::json(*f->max_velocity) : nlohmann::json(nullptr)},
                          {"max_kappa", f->max_kappa ? nlohmann::json(*f->max_kappa) : nlohmann::json(nullptr)},
                          {"min_sigma", f->min_sigma ? nlohmann::json(*f->min_sigma) : nlohmann::json(nullptr)},
                          {"center_source", center_source},
                          {"notes", notes}};
            if (data)
              in.data_file = {{"path", f->data}, {"sha256", data->sha256}, {"points", data->size()},
                              {"label_convention", "0 = safe, 1 = unsafe (.mat: 0 = safe, 1-4 = boundary samples)"}};
            in.created_utc = f->reproducible ? "" : UtcNow();
            in.warnings = warnings;
            nlohmann::json j = reports::CertificateToJson(cert, in);
            if (f->reproducible) reports::RemoveTimings(&j);
            reports::ReportPaths paths{f->json.empty() ? "-" : f->json, f->html, f->junit, f->markdown};
            paths.markdown_append = f->markdown_append;
            reports::WriteReports(j, paths);
            std::cerr << "diffeocert certify: " << verify::VerdictName(cert.verdict) << " at radius "
                      << FormatDouble(cert.radius) << " (" << cert.explanation << ")\n";
            return verify::ExitCodeFor(cert.verdict);
          }};
}

}  // namespace diffeocert::cli
