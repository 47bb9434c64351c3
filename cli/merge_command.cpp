// certify --shard K/N (the shard's side) and diffeocert merge: the gate split
// by boundary edge over processes or machines, merged into the certificate a
// single run gives (timings apart).
#include <tbb/global_control.h>
#include <unistd.h>

#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <set>

#include "cli/plan_cli.h"
#include "cli/progress_reporter.h"
#include "cli/shard_support.h"
#include <diffeocert/api/certify_job.h>
#include <diffeocert/api/plan_merge.h>
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/reports/partial_certificate.h>
#include <diffeocert/reports/write_reports.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/labelled_data.h>
#include <diffeocert/src/load_map.h>
#include <diffeocert/src/safetensors.h>
#include <diffeocert/src/sha256.h>
#include <diffeocert/verify/certificate_parts.h>
#include <diffeocert/verify/claim_checks.h>
#include <diffeocert/verify/methods.h>

namespace diffeocert::cli {

namespace {

using nlohmann::json;

json Point(const Eigen::Vector2d& p) { return {p.x(), p.y()}; }

// What the merge re-derives from the model and the job before it merges
// (docs/trust-model.md): the centre and the centre check always; each
// shard's share of the boundary proof where every shard proved the whole
// boundary anyway (at most kMaxEdgesForWholeBoundaryInEveryShard edges), and
// otherwise the parts' edges against their shard labels; every tile's records
// re-evaluated and its aggregates against them. A part that differs is
// refused, naming the file and the field.
struct RecheckedParts {
  std::vector<verify::CertificatePart> parts;
  bool boundary_recomputed = false;
  int64_t edges = 0, tiles_from_parts = 0, records_reevaluated = 0;
};

RecheckedParts RecheckParts(const verify::CertifyRequest& q, const DiffeoMap& map,
                            const verify::MapEnclosure& enclosure, const std::vector<reports::ParsedPart>& parsed) {
  RecheckedParts out;
  const Eigen::Vector2d center = verify::CenterOf(q);
  const verify::CenterCheck center_check =
      verify::CheckCenterPreimage(enclosure, *q.safe_set, q.normalization, center, q.center_point_world);
  const std::vector<geometry::BoundaryEdge> boundary = q.safe_set->BoundaryEdges();
  out.edges = static_cast<int64_t>(boundary.size());
  out.boundary_recomputed = out.edges <= verify::kMaxEdgesForWholeBoundaryInEveryShard;
  const verify::ClearanceOptions options = verify::ClearanceOptionsOf(q);
  for (const reports::ParsedPart& p : parsed) {
    const verify::ClearancePart& c = p.part.clearance;
    const std::string shard = "shard " + std::to_string(c.shard.index) + "/" + std::to_string(c.shard.count);
    if (c.edges != out.edges)
      ThrowDataError(p.source + ": clearance.edges: " + std::to_string(c.edges) + ", the safe set has " +
                     std::to_string(out.edges) + " boundary edges");
    if (!out.boundary_recomputed) {
      std::vector<std::pair<std::string, int>> edges = {{"clearance.sweep.pass1.edge", c.sweep.pass1.edge},
                                                        {"clearance.pass1_witness.edge", c.pass1_witness.edge},
                                                        {"clearance.final_witness.edge", c.final_witness.edge},
                                                        {"clearance.samples.edge", c.samples.edge}};
      for (size_t i = 0; i < c.sweep.refined.size(); ++i)
        edges.push_back(
            {"clearance.sweep.refined[" + std::to_string(i) + "].bounds.edge", c.sweep.refined[i].bounds.edge});
      for (const auto& [field, e] : edges)
        if (e >= 0 && !c.shard.Contains(e))
          ThrowDataError(p.source + ": " + field + ": edge " + std::to_string(e) + " is not " + shard +
                         "'s (a relabelled or edited part)");
      // The parts account for every edge exactly once (their labels are one
      // split, CheckOneSplit; each part's per-edge bounds are its label's).
      if (const auto problem = verify::RecheckSweepEdges(enclosure, boundary, q.normalization, center, c.sweep))
        ThrowDataError(p.source + ": " + problem->field + ": " + problem->what);
    }
    verify::CertificatePart recomputed = p.part;
    recomputed.center = center;
    recomputed.center_check = center_check;
    if (out.boundary_recomputed)
      recomputed.clearance =
          verify::BoundaryClearancePart(enclosure, *q.safe_set, q.normalization, center, options, c.shard);
    const std::string field = reports::FirstDifferenceFromRecomputed(p, recomputed);
    if (!field.empty())
      ThrowDataError(p.source + ": " + field + ": not what the merge recomputes for " + shard +
                     " from the model and the job (an edited, stale or relabelled part)");
    if (recomputed.local_constants) {
      // Each tile once here; in one part only, as each must be its shard's
      // (MergeCertificateParts) and the shards are disjoint; the merge
      // enumerates the tiles no part brought.
      std::set<int> seen;
      const auto& tiles = recomputed.local_constants->tiles;
      for (size_t i = 0; i < tiles.size(); ++i) {
        const std::string at = p.source + ": local_constants.tiles[" + std::to_string(i) + "]";
        if (!seen.insert(tiles[i].index).second)
          ThrowDataError(at + ".index: tile " + std::to_string(tiles[i].index) + " given twice");
        if (const auto problem = verify::RecheckRegionTile(map, tiles[i]))
          ThrowDataError(at + "." + problem->field + ": " + problem->what + " (an edited or stale part)");
        out.records_reevaluated +=
            static_cast<int64_t>(tiles[i].min_sigma_min.size() + tiles[i].max_sigma_max.size() +
                                 tiles[i].max_sigma_max_hull.size() + tiles[i].max_velocity.size());
      }
      out.tiles_from_parts += static_cast<int64_t>(tiles.size());
    }
    out.parts.push_back(std::move(recomputed));
  }
  return out;
}

// The part(s) a merged bound came from, for the refusal's message.
std::string BoundSource(const std::vector<reports::ParsedPart>& parsed, const verify::Certificate& c,
                        const std::string& field) {
  std::string all;
  for (const auto& p : parsed) all += (all.empty() ? "" : ", ") + p.source;
  if (!c.local_constants) return all;
  const auto& l = *c.local_constants;
  for (const auto& p : parsed) {
    if (!p.part.local_constants) continue;
    for (const auto& t : p.part.local_constants->tiles) {
      const bool from_here =
          (field.find("sigma_min") != std::string::npos && t.sigma_min_lower == l.sigma_min.lower_bound) ||
          (field.find("sigma_max.") != std::string::npos && t.sigma_max_upper == l.sigma_max.upper_bound) ||
          (field.find("sigma_max_hull") != std::string::npos &&
           t.sigma_max_hull_upper == l.sigma_max_hull.upper_bound) ||
          (field.find("velocity") != std::string::npos && t.velocity_upper * l.lambda == l.velocity.upper_bound) ||
          (field.find("kappa") != std::string::npos && t.kappa_upper == l.kappa_upper);
      if (from_here) return p.source;
    }
  }
  return all;
}

json MergedFromJson(const std::vector<reports::ParsedPart>& parsed, const std::map<std::string, std::string>& sha256,
                    const RecheckedParts& r, const verify::Certificate& c) {
  json parts = json::array();
  for (const auto& p : parsed)
    parts.push_back(
        {{"path", p.source},
         {"shard", std::to_string(p.part.clearance.shard.index) + "/" + std::to_string(p.part.clearance.shard.count)},
         {"sha256", sha256.at(p.source)}});
  json reverified = {
      {"center", "recomputed from the model and the job, compared with every part's"},
      {"center_check", "recomputed, compared with every part's"},
      {"boundary_clearance",
       r.boundary_recomputed
           ? "every shard's share recomputed (" + std::to_string(r.edges) + " edges, at most " +
                 std::to_string(verify::kMaxEdgesForWholeBoundaryInEveryShard) +
                 ": each shard proved the whole boundary) and compared with its part, field by field"
           : "the witness re-evaluated with the rounding bounded, every edge a part names checked against its shard, "
             "the bounds checked against the witness; every edge's pass-1 lower bound present in exactly one part "
             "(its shard's), checked against |g - c| re-evaluated at the edge's start, their minimum against the "
             "part's pass 1"},
      {"witnesses",
       "every bound of the merged certificate checked against its witness, re-evaluated with the model, "
       "and against its counterpart"},
      {"computed_by_the_merge", "coverage, data, gradient flow, moving goal, gates, figures"}};
  json taken = json::array();
  if (!r.boundary_recomputed)
    taken.push_back("boundary_clearance: the exact sweep's piece bounds of every part (" + std::to_string(r.edges) +
                    " edges: recomputing them is the work the split saves)");
  if (c.local_constants && r.tiles_from_parts > 0) {
    reverified["local_constants"] = "every tile's " + std::to_string(r.records_reevaluated) +
                                    " records re-evaluated (the Jacobian inside each cell) and the tile's bounds "
                                    "checked against them and against the Jacobian at the sampling pre-pass's points "
                                    "in the tile, its area sums against the tile's area; tiles no part brought "
                                    "enumerated by the merge";
    taken.push_back("local_constants: the proved bounds of the cells no record names, in " +
                    std::to_string(r.tiles_from_parts) +
                    " tiles the parts enumerated (re-enumerating them is the "
                    "work the split saves)");
  }
  return {{"parts", parts}, {"reverified", reverified}, {"taken_from_parts", taken}};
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
  j["method"] = verify::ClearanceMethodEntryOf(c.method).flag_name;
  j["exact"] = {{"refine", c.exact.refine},
                {"max_refined_pieces", c.exact.max_refined_pieces},
                {"chunks", c.exact.chunks},
                {"cutoff", c.exact.cutoff},
                {"cutoff_samples", c.exact.cutoff_samples}};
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
  auto* app = root.add_subcommand("merge",
                                  "Merge the partial certificates of `certify --shard K/N` into the certificate one "
                                  "run gives, or the partial plans "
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
  AddThreadsOption(app, &f->threads,
                   "Worker threads, 1 to 1024 (default: all cores); the certificate does not depend on it");
  auto plan = std::make_shared<PlanMergeFlags>();
  AddPlanMergeOptions(app, plan.get());
  return {app, [=]() {
            // Partial plans (api/plan_merge.h) take --json/--csv/--svg and their inputs' flags.
            const bool plans = api::ArePlanParts(f->parts);
            for (const NamedPath& p : plans ? std::vector<NamedPath>{{"--html", f->reports.html},
                                                                     {"--junit", f->reports.junit},
                                                                     {"--markdown", f->reports.markdown},
                                                                     {"--figures", f->reports.figures},
                                                                     {"--data", f->data}}
                                            : std::vector<NamedPath>{{"--csv", plan->csv},
                                                                     {"--svg", plan->svg},
                                                                     {"--certificate", plan->inputs.certificate},
                                                                     {"--starts", plan->inputs.starts},
                                                                     {"--goals", plan->inputs.goals}})
              if (!p.path.empty())
                ThrowUsageError("merge: " + p.flag + " is for partial " + (plans ? "certificates" : "plans") +
                                "; these parts are partial " + (plans ? "plans" : "certificates"));
            if (plans) {
              std::unique_ptr<tbb::global_control> plan_threads;
              if (f->threads > 0)
                plan_threads =
                    std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, f->threads);
              PlanMergeFlags m = *plan;
              m.inputs.model = f->model;
              m.inputs.safe_set = f->safe_set;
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
            std::map<std::string, std::string> part_sha256;
            for (const std::string& path : f->parts) {
              json j;
              const std::string text = ReadFileToString(path);
              part_sha256[path] = Sha256Hex(text);
              try {
                j = json::parse(text);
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
            // As certify: the figures' data when the parts were made --with-figures
            // or when this merge writes an output that draws them.
            job.figures = job.figures || f->reports.DrawsFigures();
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

            const std::unique_ptr<verify::MapEnclosure> enclosure = verify::MapEnclosure::For(*loaded.map);
            const RecheckedParts rechecked = RecheckParts(prepared->request, *loaded.map, *enclosure, parsed);
            const auto& q = prepared->request;
            verify::Certificate cert;
            try {
              std::vector<verify::ClearancePart> shares;
              for (const auto& p : rechecked.parts) shares.push_back(p.clearance);
              // The boundary's claims first: the rest of the merge runs on its radius.
              if (const auto problem =
                      verify::RecheckClearanceClaims(*enclosure, *q.safe_set, q.normalization,
                                                     rechecked.parts[0].center, verify::MergeClearanceParts(shares)))
                ThrowDataError(BoundSource(parsed, cert, problem->field) + ": merged " + problem->field + ": " +
                               problem->what + ": the parts claim what the model does not give (edited or stale)");
              cert = verify::MergeCertificateParts(prepared->request, rechecked.parts, enclosure.get());
            } catch (const Error& e) {
              // A tile the enumeration refuses: named by the part that brought it.
              const std::string what = e.what(), tag = "precomputed tile ";
              if (e.code() == ExitCode::kDataError && what.find(tag) != std::string::npos) {
                const int index = std::atoi(what.c_str() + what.find(tag) + tag.size());
                for (const auto& p : parsed)
                  if (p.part.local_constants)
                    for (size_t i = 0; i < p.part.local_constants->tiles.size(); ++i)
                      if (p.part.local_constants->tiles[i].index == index)
                        ThrowDataError(p.source + ": local_constants.tiles[" + std::to_string(i) + "]: " + what);
              }
              // Parts whose shares do not fit together (possible only where the
              // merge took the sweep from them: a long boundary) are bad data.
              if (e.code() != ExitCode::kInternal || rechecked.boundary_recomputed) throw;
              ThrowDataError(BoundSource(parsed, cert, "") + ": the parts' boundary clearance does not merge (" +
                             std::string(e.what()) + "): edited, stale or not one split");
            }
            if (const auto problem =
                    verify::RecheckCertificateClaims(*loaded.map, *enclosure, *q.safe_set, q.normalization, cert))
              ThrowDataError(BoundSource(parsed, cert, problem->field) + ": merged " + problem->field + ": " +
                             problem->what + ": the parts claim what the model does not give (edited or stale)");
            api::CertifyOutcome out = api::FinishCertify(job, *prepared, *loaded.map, cert);
            out.certificate["merged_from"] = MergedFromJson(parsed, part_sha256, rechecked, cert);
            if (progress) progress->Finish();
            reports::WriteReports(out.certificate, paths);
            std::cerr << "diffeocert merge: " << parsed.size() << " shards: " << out.summary << "\n";
            return out.exit_code;
          }};
}

}  // namespace diffeocert::cli
