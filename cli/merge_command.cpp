// certify --shard K/N (the shard's side) and diffeocert merge: the gate split
// by boundary edge over processes or machines, merged into the certificate a
// single run gives (timings apart).
#include <tbb/global_control.h>
#include <unistd.h>

#include <iomanip>
#include <iostream>
#include <optional>

#include "api/certify_job.h"
#include "cli/plan_job.h"
#include "cli/progress_reporter.h"
#include "cli/shard_support.h"
#include "geometry/safe_set.h"
#include "reports/partial_certificate.h"
#include "reports/write_reports.h"
#include "src/error.h"
#include "src/labelled_data.h"
#include "src/load_map.h"
#include "src/safetensors.h"
#include "verify/certificate_parts.h"

namespace diffeocert::cli {

namespace {

using nlohmann::json;

json Point(const Eigen::Vector2d& p) { return {p.x(), p.y()}; }

const char* MethodKey(verify::ClearanceMethod m) {
  switch (m) {
    case verify::ClearanceMethod::kAuto: return "auto";
    case verify::ClearanceMethod::kExact: return "exact";
    case verify::ClearanceMethod::kBranchAndBound: return "branch-and-bound";
    case verify::ClearanceMethod::kSearch: return "search";
  }
  return "?";
}

}  // namespace

verify::EdgeShard ParseShard(const std::string& text) {
  const std::size_t slash = text.find('/');
  verify::EdgeShard s;
  try {
    if (slash == std::string::npos) throw std::invalid_argument("no slash");
    std::size_t used = 0;
    s.index = std::stoi(text.substr(0, slash), &used);
    if (used != slash) throw std::invalid_argument("junk");
    const std::string n = text.substr(slash + 1);
    s.count = std::stoi(n, &used);
    if (used != n.size()) throw std::invalid_argument("junk");
  } catch (const std::exception&) {
    ThrowUsageError("--shard: expected K/N (e.g. 2/8), got '" + text + "'");
  }
  if (!(s.count >= 1 && s.index >= 1 && s.index <= s.count))
    ThrowUsageError("--shard: need 1 <= K <= N, got '" + text + "'");
  return s;
}

json RequestToJson(const verify::CertifyRequest& q, const std::string& data_path, const std::string& data_sha256) {
  const auto& c = q.clearance;
  json j;
  j["center"] = q.center ? Point(*q.center) : json(nullptr);
  j["center_point"] = q.center_point_world ? Point(*q.center_point_world) : json(nullptr);
  j["radius"] = q.radius ? json(*q.radius) : json("max");
  j["normalization"] = {{"scale", ToJson(q.normalization.scale)}, {"offset", ToJson(q.normalization.offset)}};
  j["method"] = MethodKey(c.method);
  j["exact"] = {{"refine", c.exact.refine}, {"max_refined_pieces", c.exact.max_refined_pieces}, {"chunks", c.exact.chunks},
                {"cutoff", c.exact.cutoff}, {"cutoff_samples", c.exact.cutoff_samples}};
  j["branch_and_bound"] = {{"tolerance", c.branch_and_bound.tolerance},
                           {"max_boxes", c.branch_and_bound.max_boxes},
                           {"time_limit_seconds", c.branch_and_bound.time_limit_seconds},
                           {"initial_boxes_per_edge", c.branch_and_bound.initial_boxes_per_edge}};
  j["run_search"] = c.run_search;
  j["search"] = {{"global_evaluations", c.search.global_evaluations},
                 {"starts", c.search.starts},
                 {"samples_per_edge", c.search.samples_per_edge},
                 {"cross_check_min_samples", c.search.cross_check_min_samples},
                 {"cross_check_samples_per_edge", c.search.cross_check_samples_per_edge},
                 {"cross_check_piece_points", c.search.cross_check_piece_points},
                 {"cross_check_ipopt", c.search.cross_check_ipopt},
                 {"cross_check_iterations", c.search.cross_check_iterations}};
  j["full_search"] = c.full_search;
  j["coverage"] = {{"measure", q.measure_coverage},
                   {"initial_points", q.coverage.initial_points},
                   {"max_points", q.coverage.max_points},
                   {"max_chord_relative", q.coverage.max_chord_relative}};
  const auto& lc = q.local_constants;
  j["local_constants"] = {{"certify", q.certify_local_constants},
                          {"lambda", lc.lambda},
                          {"tolerance", lc.tolerance},
                          {"max_boxes", lc.max_boxes},
                          {"velocity_pair_search", lc.velocity_pair_search},
                          {"regions",
                           {{"tiles_per_axis", lc.regions.tiles_per_axis},
                            {"max_regions", lc.regions.max_regions},
                            {"time_limit_seconds", lc.regions.time_limit_seconds},
                            {"max_flip_sets", lc.regions.max_flip_sets},
                            {"candidates", lc.regions.candidates},
                            {"raster", lc.regions.raster}}}};
  auto optional = [](const std::optional<double>& v) { return v ? json(*v) : json(nullptr); };
  j["gates"] = {{"max_velocity_world", optional(q.gates.max_velocity_world)},
                {"max_kappa", optional(q.gates.max_kappa)},
                {"min_sigma", optional(q.gates.min_sigma)}};
  j["data"] = data_path.empty() ? json(nullptr) : json{{"path", data_path}, {"sha256", data_sha256}};
  return j;
}

int WriteCertifyShard(const api::CertifyJob& job, const verify::EdgeShard& shard, const std::string& json_path) {
  std::unique_ptr<tbb::global_control> threads;
  if (job.threads > 0)
    threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, job.threads);
  const LoadedMap loaded = LoadMapWithProvenance(job.model);
  const std::unique_ptr<api::PreparedCertify> prepared = api::PrepareCertify(job, *loaded.map, loaded.sha256);
  const verify::CertificatePart part = verify::CertifyPart(prepared->request, shard);
  // PrepareCertify has read and hashed the data file already.
  const std::string data_sha = prepared->data ? prepared->data->sha256 : "";
  WriteJson(reports::PartToJson(part, prepared->inputs,
                                RequestToJson(prepared->request, job.property.data.value_or(""), data_sha),
                                api::CertifyJobToJson(job)),
            json_path);
  const auto& s = part.clearance.sweep;
  std::cerr << "diffeocert certify: shard " << shard.index << "/" << shard.count << " written (" << s.pieces
            << " pieces";
  if (part.local_constants)
    std::cerr << ", " << part.local_constants->tiles.size() << " of " << part.local_constants->tiles_total
              << " local-constant tiles";
  std::cerr << "; merge every shard with `diffeocert merge`)\n";
  return 0;
}

Command AddMergeCommand(CLI::App& root) {
  auto* app = root.add_subcommand(
      "merge",
      "Merge the partial certificates of `certify --shard K/N` into the certificate one run gives, or the partial plans "
      "of `plan --shard K/N` into the plan one run gives");
  struct Flags {
    std::vector<std::string> parts;
    std::string json, model, safe_set, data;
    ReportFlags reports;
    bool reproducible = false, quiet = false;
    int threads = 0;
  };
  auto f = std::make_shared<Flags>();
  app->add_option("parts", f->parts, "Partial certificates or partial plans (JSON), one per shard 1..N")->required();
  app->add_option("--json", f->json, "Write the merged certificate (or plan) here (default: stdout)");
  f->reports.Add(app);
  app->add_option("--model", f->model, "The model, where the parts' path does not reach it (checked by SHA-256)");
  app->add_option("--safe-set", f->safe_set, "The safe set, where the parts' source does not reach it (checked)");
  app->add_option("--data", f->data, "The labelled data, where the parts' path does not reach it (checked)");
  app->add_flag("--reproducible", f->reproducible,
                "Leave out wall times and the timestamp (also when the shards ran with --reproducible)");
  app->add_flag("--quiet", f->quiet, "No progress on stderr (shown only when stderr is a terminal)");
  AddThreadsOption(app, &f->threads, "Worker threads, 1 to 1024 (default: all cores); the certificate does not depend on it");
  auto plan = std::make_shared<PlanMergeFlags>();
  AddPlanMergeOptions(app, plan.get());
  return {app, [=]() {
            // Partial plans (cli/plan_merge.cpp) take --json/--csv/--svg and their inputs' flags.
            const bool plans = ArePlanParts(f->parts);
            for (const NamedPath& p : plans ? std::vector<NamedPath>{{"--html", f->reports.html}, {"--junit", f->reports.junit},
                                                                     {"--markdown", f->reports.markdown},
                                                                     {"--figures", f->reports.figures}, {"--data", f->data}}
                                            : std::vector<NamedPath>{{"--csv", plan->csv}, {"--svg", plan->svg},
                                                                     {"--certificate", plan->certificate},
                                                                     {"--starts", plan->starts}, {"--goals", plan->goals}})
              if (!p.path.empty())
                ThrowUsageError("merge: " + p.flag + " is for partial " + (plans ? "certificates" : "plans") +
                                "; these parts are partial " + (plans ? "plans" : "certificates"));
            if (plans) {
              std::unique_ptr<tbb::global_control> plan_threads;
              if (f->threads > 0)
                plan_threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, f->threads);
              PlanMergeFlags m = *plan;
              m.model = f->model;
              m.safe_set = f->safe_set;
              return MergePlanParts(f->parts, f->json, f->reproducible, m);
            }
            const reports::ReportPaths paths = f->reports.Paths(f->json.empty() ? "-" : f->json);
            reports::CheckReportPaths(paths);
            std::vector<NamedPath> inputs{{"--model", f->model}, {"--safe-set", f->safe_set}, {"--data", f->data}};
            for (const std::string& part : f->parts) inputs.push_back({"part", part});
            CheckOutputsAreNotInputs(inputs, f->reports.Files(f->json));
            std::unique_ptr<tbb::global_control> threads;
            if (f->threads > 0)
              threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, f->threads);
            std::vector<reports::ParsedPart> parsed;
            for (const std::string& path : f->parts) {
              json j;
              try {
                j = json::parse(ReadFileToString(path));
              } catch (const json::exception& e) {
                ThrowDataError(path + ": not valid JSON (" + std::string(e.what()).substr(0, 100) + ")");
              }
              parsed.push_back(reports::PartFromJson(j, path));
            }
            parsed = reports::CheckOneSplit(std::move(parsed));
            const reports::ParsedPart& first = parsed.front();

            // The job every shard ran, on the inputs it names (or the flags'),
            // each checked against the parts by SHA-256 and resolved as
            // `certify` resolves it; then the rest of the certificate
            // (coverage, local constants, data, gradient flow, figures, gates)
            // exactly as one run makes it.
            api::CertifyJob job = api::CertifyJobFromJson(first.job, first.source);
            if (!f->model.empty()) job.model = f->model;
            if (!f->safe_set.empty())
              job.property.safe_set = api::SafeSetSource{api::SafeSetSource::Kind::kFile, f->safe_set};
            const json& recorded_data = first.request.at("data");
            if (!f->data.empty()) {
              if (recorded_data.is_null()) ThrowUsageError("--data: the parts were made without labelled data");
              job.property.data = f->data;
            }
            job.reproducible = job.reproducible || f->reproducible;
            job.on_note = [](const std::string& line) { std::cerr << "diffeocert merge: " << line << "\n"; };
            std::unique_ptr<ProgressReporter> progress;
            if (!f->quiet && isatty(STDERR_FILENO)) {
              progress = std::make_unique<ProgressReporter>(std::cerr);
              job.progress = progress->Callback();
            }
            const LoadedMap loaded = LoadMapWithProvenance(job.model);
            if (loaded.sha256 != first.inputs.model_sha256)
              ThrowDataError(job.model + ": SHA-256 " + loaded.sha256 + " is not the parts' model (" +
                             first.inputs.model_sha256 + ")");
            const std::unique_ptr<api::PreparedCertify> prepared = api::PrepareCertify(job, *loaded.map, loaded.sha256);
            if (prepared->inputs.safe_set_sha256 != first.inputs.safe_set_sha256)
              ThrowDataError(job.property.safe_set->Describe(job.property_path) +
                             ": not the parts' safe set (SHA-256 of its WKT differs)");
            if (prepared->data && prepared->data->sha256 != recorded_data.at("sha256").get<std::string>())
              ThrowDataError(*job.property.data + ": not the parts' data file (SHA-256 differs)");
            const json resolved = RequestToJson(
                prepared->request, recorded_data.is_null() ? "" : recorded_data.at("path").get<std::string>(),
                prepared->data ? prepared->data->sha256 : "");
            if (resolved != first.request) {
              std::string key;
              for (auto it = resolved.begin(); it != resolved.end() && key.empty(); ++it)
                if (!first.request.contains(it.key()) || first.request.at(it.key()) != it.value()) key = it.key();
              ThrowDataError(first.source + ": request" + (key.empty() ? "" : "." + key) +
                             ": the parts' job resolves to another request here");
            }

            std::vector<verify::CertificatePart> parts;
            for (const auto& p : parsed) parts.push_back(p.part);
            const std::unique_ptr<verify::MapEnclosure> enclosure = verify::MapEnclosure::For(*loaded.map);
            const verify::Certificate cert = verify::MergeCertificateParts(prepared->request, parts, enclosure.get());
            const api::CertifyOutcome out = api::FinishCertify(job, *prepared, *loaded.map, cert);
            if (progress) progress->Finish();
            reports::WriteReports(out.certificate, paths);
            std::cerr << "diffeocert merge: " << parsed.size() << " shards: " << out.summary << "\n";
            return out.exit_code;
          }};
}

}  // namespace diffeocert::cli
