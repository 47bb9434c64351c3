// certify --shard K/N (the shard's side) and diffeocert merge: the gate split
// by boundary edge over processes or machines, merged into the certificate a
// single run gives (timings apart).
#include <tbb/global_control.h>

#include <iomanip>
#include <iostream>
#include <optional>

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
  j["exact"] = {{"refine", c.exact.refine}, {"max_refined_pieces", c.exact.max_refined_pieces}, {"chunks", c.exact.chunks}};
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

verify::CertifyRequest RequestFromJson(const json& j, const std::string& source) {
  verify::CertifyRequest q;
  try {
    auto point = [](const json& p) { return Eigen::Vector2d(p.at(0).get<double>(), p.at(1).get<double>()); };
    if (!j.at("center").is_null()) q.center = point(j.at("center"));
    if (!j.at("center_point").is_null()) q.center_point_world = point(j.at("center_point"));
    if (j.at("radius").is_number()) q.radius = j.at("radius").get<double>();
    const auto scale = j.at("normalization").at("scale").get<std::vector<double>>();
    const auto offset = j.at("normalization").at("offset").get<std::vector<double>>();
    q.normalization = Normalization::FromLists(scale, offset, static_cast<int>(scale.size()));
    const std::string method = j.at("method").get<std::string>();
    q.clearance.method = method == "exact"              ? verify::ClearanceMethod::kExact
                         : method == "branch-and-bound" ? verify::ClearanceMethod::kBranchAndBound
                         : method == "search"           ? verify::ClearanceMethod::kSearch
                                                        : verify::ClearanceMethod::kAuto;
    const json& e = j.at("exact");
    q.clearance.exact.refine = e.at("refine").get<bool>();
    q.clearance.exact.max_refined_pieces = e.at("max_refined_pieces").get<int>();
    q.clearance.exact.chunks = e.at("chunks").get<int>();
    const json& b = j.at("branch_and_bound");
    q.clearance.branch_and_bound.tolerance = b.at("tolerance").get<double>();
    q.clearance.branch_and_bound.max_boxes = b.at("max_boxes").get<int64_t>();
    q.clearance.branch_and_bound.time_limit_seconds = b.at("time_limit_seconds").get<double>();
    q.clearance.branch_and_bound.initial_boxes_per_edge = b.at("initial_boxes_per_edge").get<int>();
    q.clearance.run_search = j.at("run_search").get<bool>();
    const json& s = j.at("search");
    q.clearance.search.global_evaluations = s.at("global_evaluations").get<int>();
    q.clearance.search.starts = s.at("starts").get<int>();
    q.clearance.search.samples_per_edge = s.at("samples_per_edge").get<int>();
    q.clearance.search.cross_check_min_samples = s.at("cross_check_min_samples").get<int>();
    q.clearance.search.cross_check_samples_per_edge = s.at("cross_check_samples_per_edge").get<double>();
    q.clearance.search.cross_check_piece_points = s.at("cross_check_piece_points").get<int>();
    q.clearance.search.cross_check_ipopt = s.at("cross_check_ipopt").get<bool>();
    q.clearance.search.cross_check_iterations = s.at("cross_check_iterations").get<int>();
    q.clearance.full_search = j.at("full_search").get<bool>();
    const json& c = j.at("coverage");
    q.measure_coverage = c.at("measure").get<bool>();
    q.coverage.initial_points = c.at("initial_points").get<int>();
    q.coverage.max_points = c.at("max_points").get<int>();
    q.coverage.max_chord_relative = c.at("max_chord_relative").get<double>();
    const json& l = j.at("local_constants");
    auto& lc = q.local_constants;
    q.certify_local_constants = l.at("certify").get<bool>();
    lc.lambda = l.at("lambda").get<double>();
    lc.tolerance = l.at("tolerance").get<double>();
    lc.max_boxes = l.at("max_boxes").get<int64_t>();
    lc.velocity_pair_search = l.at("velocity_pair_search").get<bool>();
    const json& r = l.at("regions");
    lc.regions.tiles_per_axis = r.at("tiles_per_axis").get<int>();
    lc.regions.max_regions = r.at("max_regions").get<int64_t>();
    lc.regions.time_limit_seconds = r.at("time_limit_seconds").get<double>();
    lc.regions.max_flip_sets = r.at("max_flip_sets").get<int>();
    lc.regions.candidates = r.at("candidates").get<int>();
    lc.regions.raster = r.at("raster").get<int>();
    const json& g = j.at("gates");
    auto optional = [](const json& v) { return v.is_null() ? std::optional<double>() : std::optional<double>(v.get<double>()); };
    q.gates.max_velocity_world = optional(g.at("max_velocity_world"));
    q.gates.max_kappa = optional(g.at("max_kappa"));
    q.gates.min_sigma = optional(g.at("min_sigma"));
  } catch (const json::exception& e) {
    ThrowDataError(source + ": request: " + std::string(e.what()).substr(0, 120));
  } catch (const Error& e) {
    ThrowDataError(source + ": request: " + e.what());
  }
  if (q.center.has_value() == q.center_point_world.has_value())
    ThrowDataError(source + ": request: exactly one of center, center_point");
  try {
    q.clearance.Validate();
  } catch (const std::invalid_argument& e) {
    ThrowDataError(source + ": request: " + e.what());
  }
  return q;
}

int WriteCertifyShard(const verify::CertifyRequest& q, const verify::EdgeShard& shard,
                      const reports::InputDescription& inputs, const json& request, const std::string& json_path) {
  const verify::CertificatePart part = verify::CertifyPart(q, shard);
  WriteJson(reports::PartToJson(part, inputs, request), json_path);
  const auto& s = part.clearance.sweep;
  std::cerr << "diffeocert certify: shard " << shard.index << "/" << shard.count << " written (" << s.pieces
            << " pieces; merge every shard with `diffeocert merge`)\n";
  return 0;
}

Command AddMergeCommand(CLI::App& root) {
  auto* app = root.add_subcommand(
      "merge", "Merge the partial certificates of `certify --shard K/N` into the certificate one run gives");
  struct Flags {
    std::vector<std::string> parts;
    std::string json, html, junit, markdown, model, safe_set, data;
    int threads = 0;
  };
  auto f = std::make_shared<Flags>();
  app->add_option("parts", f->parts, "Partial certificates (JSON), one per shard 1..N")->required();
  app->add_option("--json", f->json, "Write the merged certificate here (default: stdout)");
  app->add_option("--html", f->html, "Write an HTML report with figures");
  app->add_option("--junit", f->junit, "Write a JUnit XML report");
  app->add_option("--markdown", f->markdown, "Write a Markdown summary");
  app->add_option("--model", f->model,
                  "The model, where the parts' path does not reach it (needed for coverage, local bounds, data)");
  app->add_option("--safe-set", f->safe_set, "The safe set, where the parts' source does not reach it");
  app->add_option("--data", f->data, "The labelled data, where the parts' path does not reach it");
  AddThreadsOption(app, &f->threads, "Worker threads, 1 to 1024 (default: all cores)");
  return {app, [=]() {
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
            verify::CertifyRequest q = RequestFromJson(first.request, first.source);
            std::vector<verify::CertificatePart> parts;
            for (const auto& p : parsed) parts.push_back(p.part);

            // Coverage, local bounds and data need the certified radius, so
            // they run here, on the inputs the parts name (checked by SHA-256).
            const bool finish = q.measure_coverage || q.certify_local_constants || !first.request.at("data").is_null();
            std::unique_ptr<DiffeoMap> map;
            std::optional<geometry::SafeSet> safe_set;
            std::optional<LabelledData> data;
            std::unique_ptr<verify::MapEnclosure> enclosure;
            if (finish) {
              const std::string model = f->model.empty() ? first.inputs.model_path : f->model;
              if (model != "shear") {
                const std::string sha = Sha256Hex(ReadFileToString(model));
                if (sha != first.inputs.model_sha256)
                  ThrowDataError(model + ": SHA-256 " + sha + " is not the parts' model (" + first.inputs.model_sha256 + ")");
              }
              map = LoadMap(model);
              const std::string source = f->safe_set.empty() ? first.inputs.safe_set_source : f->safe_set;
              safe_set = source == "scenario:corridor" ? geometry::SafeSet::Corridor() : geometry::SafeSet::ReadFile(source);
              if (Sha256Hex(safe_set->ToWkt()) != first.inputs.safe_set_sha256)
                ThrowDataError(source + ": not the parts' safe set (SHA-256 of its WKT differs)");
              const json& d = first.request.at("data");
              if (!d.is_null()) {
                const std::string path = f->data.empty() ? d.at("path").get<std::string>() : f->data;
                if (Sha256Hex(ReadFileToString(path)) != d.at("sha256").get<std::string>())
                  ThrowDataError(path + ": not the parts' data file (SHA-256 differs)");
                data = ReadLabelledData(path);
                q.data = &*data;
              }
              q.map = map.get();
              q.safe_set = &*safe_set;
              enclosure = verify::MapEnclosure::For(*map);
            }
            const verify::Certificate cert = verify::MergeCertificateParts(q, parts, enclosure.get());
            const json j = reports::CertificateToJson(cert, first.inputs);
            reports::WriteReports(j, reports::ReportPaths{f->json.empty() ? "-" : f->json, f->html, f->junit, f->markdown});
            std::cerr << "diffeocert merge: " << parsed.size() << " shards: " << verify::VerdictName(cert.verdict)
                      << " at radius " << std::setprecision(10) << cert.radius << " (" << cert.explanation << ")\n";
            return verify::ExitCodeFor(cert.verdict);
          }};
}

}  // namespace diffeocert::cli
