#include <diffeocert/reports/partial_certificate.h>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <map>

#include <diffeocert/reports/json_field_reader.h>
#include <diffeocert/reports/split_parts.h>
#include <diffeocert/src/error.h>
#include <diffeocert/version.h>

namespace diffeocert::reports {

namespace {

using nlohmann::json;
constexpr double kInf = std::numeric_limits<double>::infinity();

// Doubles as JSON numbers (nlohmann writes 17 significant digits: exact
// round trip); infinities, which JSON lacks, as strings.
json Num(double v) {
  if (v == kInf) return "inf";
  if (v == -kInf) return "-inf";
  if (std::isnan(v)) ThrowInternal("partial certificate: NaN");
  return v;
}
json Vec(const Eigen::Vector2d& v) { return {Num(v.x()), Num(v.y())}; }

json BoundsJson(const verify::ClearanceBounds& b) {
  return {{"lower", Num(b.lower)},
          {"upper", Num(b.upper)},
          {"edge", b.edge},
          {"t", Num(b.t)},
          {"piece_lo", Num(b.piece_lo)},
          {"piece_hi", Num(b.piece_hi)},
          {"max_error", Num(b.max_error)}};
}
json WitnessJson(const verify::BoundaryWitness& w) {
  return {{"x_world", Vec(w.x_world)},
          {"x_model", Vec(w.x_model)},
          {"value", Num(w.value)},
          {"edge", w.edge},
          {"t", Num(w.t)}};
}

using Reader = JsonFieldReader;  // errors: "<source>: <path>: <what>"

verify::ClearanceBounds ReadBounds(const Reader& r) {
  verify::ClearanceBounds b;
  b.lower = r["lower"].Number();
  b.upper = r["upper"].Number();
  b.edge = r["edge"].Int();
  b.t = r["t"].Number();
  b.piece_lo = r["piece_lo"].Number();
  b.piece_hi = r["piece_hi"].Number();
  b.max_error = r["max_error"].Number();
  return b;
}
verify::BoundaryWitness ReadWitness(const Reader& r) {
  verify::BoundaryWitness w;
  w.x_world = r["x_world"].Point();
  w.x_model = r["x_model"].Point();
  w.value = r["value"].Number();
  w.edge = r["edge"].Int();
  w.t = r["t"].Number();
  return w;
}

double ReadReal(const Reader& r) { return r.NumberOrNan(); }
std::vector<double> ReadReals(const Reader& r, std::size_t n) {
  if (r.size() != n) r.Fail(r.path(), "expected " + std::to_string(n) + " numbers");
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = ReadReal(r.At(i));
  return v;
}
// Fixed-length arrays of numbers into named fields, in order.
void ReadRealsInto(const Reader& r, std::initializer_list<double*> fields) {
  const auto v = ReadReals(r, fields.size());
  std::size_t i = 0;
  for (double* f : fields) *f = v[i++];
}
void ReadIntegersInto(const Reader& r, std::initializer_list<int64_t*> fields) {
  if (r.size() != fields.size()) r.Fail(r.path(), "expected " + std::to_string(fields.size()) + " integers");
  std::size_t i = 0;
  for (int64_t* f : fields) *f = r.At(i++).Integer();
}
verify::RegionRecord ReadRecord(const Reader& r) {
  verify::RegionRecord rec;
  const Reader polygon = r["polygon"];
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const auto v = ReadReals(polygon.At(i), 2);
    rec.polygon.emplace_back(v[0], v[1]);
  }
  const auto G = ReadReals(r["G"], 4);
  rec.G << G[0], G[2], G[1], G[3];
  const auto c = ReadReals(r["c"], 2), x0 = ReadReals(r["x0"], 2);
  rec.c = Eigen::Vector2d(c[0], c[1]);
  rec.x0 = Eigen::Vector2d(x0[0], x0[1]);
  ReadRealsInto(r["sigma"], {&rec.sigma_min, &rec.sigma_max, &rec.sigma_min_lower, &rec.sigma_max_upper,
                             &rec.sigma_min_upper, &rec.sigma_max_lower});
  rec.max_distance = ReadReal(r["max_distance"]);
  rec.velocity_bound = ReadReal(r["velocity_bound"]);
  rec.meets_ball = r["meets_ball"].Bool();
  rec.jacobian_error = ReadReal(r["jacobian_error"]);
  const Reader undecided = r["undecided"];
  for (std::size_t i = 0; i < undecided.size(); ++i) {
    const auto u = ReadReals(undecided.At(i), 6);
    verify::AffineFunction2 f;
    f.value = u[0];
    f.gradient = Eigen::Vector2d(u[1], u[2]);
    f.origin = Eigen::Vector2d(u[3], u[4]);
    rec.undecided.emplace_back(f, u[5]);
  }
  return rec;
}
verify::RegionTile ReadTile(const Reader& r) {
  verify::RegionTile t;
  t.index = r["index"].Int();
  t.complete = r["complete"].Bool();
  ReadIntegersInto(r["counts"],
                   {&t.regions, &t.regions_x_prime, &t.ambiguous, &t.flip_sets, &t.flip_sets_precise, &t.fallback});
  ReadRealsInto(r["bounds"], {&t.sigma_min_lower, &t.sigma_max_upper, &t.sigma_max_hull_upper, &t.velocity_upper,
                              &t.kappa_upper, &t.max_jacobian_error, &t.x_prime_area_upper, &t.outside_area_upper});
  auto records = [&](const char* key, std::vector<verify::RegionRecord>* list) {
    const Reader a = r[key];
    for (std::size_t i = 0; i < a.size(); ++i) list->push_back(ReadRecord(a.At(i)));
  };
  records("min_sigma_min", &t.min_sigma_min);
  records("max_sigma_max", &t.max_sigma_max);
  records("max_sigma_max_hull", &t.max_sigma_max_hull);
  records("max_velocity", &t.max_velocity);
  const Reader raster = r["raster"];
  for (std::size_t i = 0; i < raster.size(); ++i) {
    const Reader px = raster.At(i);
    if (px.size() != 2) px.Fail(px.path(), "expected [pixel, value]");
    const int64_t pixel = px.At(0).Integer();
    if (pixel < 0 || pixel >= int64_t{4096} * 4096) px.Fail(px.path(), "pixel index out of range");
    t.raster.emplace_back(static_cast<int>(pixel), ReadReal(px.At(1)));
  }
  return t;
}

json CenterCheckJson(const verify::CenterCheck& c) {
  const char* status = c.status == verify::CenterCheck::Status::kInside    ? "inside"
                       : c.status == verify::CenterCheck::Status::kOutside ? "outside"
                                                                           : "undecided";
  return {{"status", status},
          {"preimage_world", Vec(c.preimage_world)},
          {"preimage_model", Vec(c.preimage_model)},
          {"radius_world", Num(c.radius_world)},
          {"detail", c.detail}};
}

// The local constants' tiles (verify/region_enumeration.h): every field, so
// that the merge combines exactly what a single run combines. NaN (a degenerate
// cell's computed value) is written as "nan".
json Real(double v) { return std::isnan(v) ? json("nan") : Num(v); }
json RecordJson(const verify::RegionRecord& r) {
  json polygon = json::array(), undecided = json::array();
  for (const auto& v : r.polygon) polygon.push_back({Real(v.x()), Real(v.y())});
  for (const auto& [f, tol] : r.undecided)
    undecided.push_back(
        {Real(f.value), Real(f.gradient.x()), Real(f.gradient.y()), Real(f.origin.x()), Real(f.origin.y()), Real(tol)});
  return {{"polygon", polygon},
          {"G", {Real(r.G(0, 0)), Real(r.G(1, 0)), Real(r.G(0, 1)), Real(r.G(1, 1))}},
          {"c", {Real(r.c.x()), Real(r.c.y())}},
          {"x0", {Real(r.x0.x()), Real(r.x0.y())}},
          {"sigma",
           {Real(r.sigma_min), Real(r.sigma_max), Real(r.sigma_min_lower), Real(r.sigma_max_upper),
            Real(r.sigma_min_upper), Real(r.sigma_max_lower)}},
          {"max_distance", Real(r.max_distance)},
          {"velocity_bound", Real(r.velocity_bound)},
          {"meets_ball", r.meets_ball},
          {"jacobian_error", Real(r.jacobian_error)},
          {"undecided", undecided}};
}
json TileJson(const verify::RegionTile& t) {
  auto records = [](const std::vector<verify::RegionRecord>& list) {
    json a = json::array();
    for (const auto& r : list) a.push_back(RecordJson(r));
    return a;
  };
  json raster = json::array();
  for (const auto& [pixel, value] : t.raster) raster.push_back({pixel, Real(value)});
  return {{"index", t.index},
          {"complete", t.complete},
          {"counts", {t.regions, t.regions_x_prime, t.ambiguous, t.flip_sets, t.flip_sets_precise, t.fallback}},
          {"bounds",
           {Real(t.sigma_min_lower), Real(t.sigma_max_upper), Real(t.sigma_max_hull_upper), Real(t.velocity_upper),
            Real(t.kappa_upper), Real(t.max_jacobian_error), Real(t.x_prime_area_upper), Real(t.outside_area_upper)}},
          {"min_sigma_min", records(t.min_sigma_min)},
          {"max_sigma_max", records(t.max_sigma_max)},
          {"max_sigma_max_hull", records(t.max_sigma_max_hull)},
          {"max_velocity", records(t.max_velocity)},
          {"raster", raster}};
}

}  // namespace

json PartToJson(const verify::CertificatePart& part, const InputDescription& in, const json& request, const json& job) {
  const verify::ClearancePart& c = part.clearance;
  json j;
  j["schema"] = kPartialCertificateSchema;
  j["tool"] = {{"name", "diffeocert"}, {"version", DIFFEOCERT_VERSION}};
  j["shard"] = {{"index", c.shard.index}, {"count", c.shard.count}};
  j["request"] = request;
  j["job"] = job;
  j["inputs"] = {{"model", {{"path", in.model_path}, {"sha256", in.model_sha256}, {"architecture", in.architecture}}},
                 {"safe_set",
                  {{"source", in.safe_set_source},
                   {"sha256", in.safe_set_sha256},
                   {"area", Num(in.safe_set_area)},
                   {"wkt", in.safe_set_wkt}}},
                 {"normalization", in.normalization}};
  j["center"] = Vec(part.center);
  j["center_check"] = CenterCheckJson(part.center_check);
  const verify::ExactSweepPart& s = c.sweep;
  json edge_lower = json::array();
  for (double v : s.edge_lower) edge_lower.push_back(Num(v));
  json refined = json::array();
  for (const auto& r : s.refined)
    refined.push_back({{"pass1_lower", Num(r.pass1_lower)},
                       {"bounds", BoundsJson(r.bounds)},
                       {"stable_layers", r.stable_layers},
                       {"unstable_layers", r.unstable_layers}});
  j["clearance"] = {{"edges", c.edges},
                    {"exact",
                     {{"refine", c.exact.refine},
                      {"max_refined_pieces", c.exact.max_refined_pieces},
                      {"chunks", c.exact.chunks},
                      {"cutoff", c.exact.cutoff},
                      {"cutoff_samples", c.exact.cutoff_samples}}},
                    {"sweep",
                     {{"pass1", BoundsJson(s.pass1)},
                      {"pieces", s.pieces},
                      {"splits", s.splits},
                      {"relaxed_units", s.relaxed_units},
                      {"cut_pieces", s.cut_pieces},
                      {"refined", refined},
                      {"unrefined_lower", Num(s.unrefined_lower)},
                      {"others_lower", Num(s.others_lower)},
                      {"edge_lower", edge_lower}}},
                    {"pass1_witness", WitnessJson(c.pass1_witness)},
                    {"final_witness", WitnessJson(c.final_witness)},
                    {"cross_check", c.cross_check},
                    {"samples",
                     {{"samples", c.samples.samples},
                      {"value", Num(c.samples.value)},
                      {"edge", c.samples.edge},
                      {"t", Num(c.samples.t)},
                      {"x_world", Vec(c.sample_world)}}},
                    {"refinement",
                     {{"t", Num(c.refinement.t)},
                      {"value", Num(c.refinement.value)},
                      {"evaluations", c.refinement.evaluations},
                      {"x_world", Vec(c.refinement_world)}}},
                    {"seconds", c.seconds},
                    {"search_seconds", c.search_seconds}};
  if (part.local_constants) {
    json tiles = json::array();
    for (const auto& t : part.local_constants->tiles) tiles.push_back(TileJson(t));
    j["local_constants"] = {{"radius", Num(part.local_constants->radius)},
                            {"tiles_total", part.local_constants->tiles_total},
                            {"tiles", tiles}};
  }
  return j;
}

ParsedPart PartFromJson(const json& j, const std::string& source) {
  const Reader root(j, source, "");
  if (!j.is_object()) root.Fail("(top level)", "expected a JSON object");
  const std::string schema = root["schema"].String();
  if (schema != kPartialCertificateSchema)
    root.Fail("schema", "'" + schema + "' is not a partial certificate (" + kPartialCertificateSchema +
                            "; a full certificate needs no merge)");
  ParsedPart out;
  out.source = source;
  const std::string version = root["tool"]["version"].String();
  if (version != DIFFEOCERT_VERSION)
    root.Fail("tool.version", "made by diffeocert " + version + ", this is " + DIFFEOCERT_VERSION +
                                  " (merge parts with the tool that made them)");
  verify::ClearancePart& c = out.part.clearance;
  c.shard.index = root["shard"]["index"].Int();
  c.shard.count = root["shard"]["count"].Int();
  if (!(c.shard.count >= 1 && c.shard.index >= 1 && c.shard.index <= c.shard.count))
    root.Fail("shard", "need 1 <= index <= count (got " + std::to_string(c.shard.index) + "/" +
                           std::to_string(c.shard.count) + ")");
  out.request = root["request"].raw();
  out.job = root["job"].raw();
  const Reader in = root["inputs"];
  out.inputs.model_path = in["model"]["path"].String();
  out.inputs.model_sha256 = in["model"]["sha256"].String();
  out.inputs.architecture = in["model"]["architecture"].raw();
  out.inputs.safe_set_source = in["safe_set"]["source"].String();
  out.inputs.safe_set_sha256 = in["safe_set"]["sha256"].String();
  out.inputs.safe_set_area = in["safe_set"]["area"].Number();
  out.inputs.safe_set_wkt = in["safe_set"]["wkt"].String();
  out.inputs.normalization = in["normalization"].raw();
  out.part.center = root["center"].Point();
  const Reader cc = root["center_check"];
  const std::string status = cc["status"].String();
  verify::CenterCheck& check = out.part.center_check;
  if (status == "inside")
    check.status = verify::CenterCheck::Status::kInside;
  else if (status == "outside")
    check.status = verify::CenterCheck::Status::kOutside;
  else if (status == "undecided")
    check.status = verify::CenterCheck::Status::kUndecided;
  else
    cc.Fail("center_check.status", "expected inside, outside or undecided");
  check.preimage_world = cc["preimage_world"].Point();
  check.preimage_model = cc["preimage_model"].Point();
  check.radius_world = cc["radius_world"].Number();
  check.detail = cc["detail"].String();

  const Reader cl = root["clearance"];
  c.edges = cl["edges"].Integer();
  c.exact.refine = cl["exact"]["refine"].Bool();
  c.exact.max_refined_pieces = cl["exact"]["max_refined_pieces"].Int();
  c.exact.chunks = cl["exact"]["chunks"].Int();
  c.exact.cutoff = cl["exact"]["cutoff"].Bool();
  c.exact.cutoff_samples = cl["exact"]["cutoff_samples"].Int();
  const Reader sw = cl["sweep"];
  verify::ExactSweepPart& s = c.sweep;
  s.shard = c.shard;
  s.pass1 = ReadBounds(sw["pass1"]);
  s.pieces = sw["pieces"].Integer();
  s.splits = sw["splits"].Integer();
  s.relaxed_units = sw["relaxed_units"].Integer();
  s.cut_pieces = sw["cut_pieces"].Integer();
  const Reader refined = sw["refined"];
  for (std::size_t i = 0; i < refined.size(); ++i) {
    const Reader r = refined.At(i);
    verify::ExactSweepPart::RefinedPiece p;
    p.pass1_lower = r["pass1_lower"].Number();
    p.bounds = ReadBounds(r["bounds"]);
    p.stable_layers = r["stable_layers"].Integer();
    p.unstable_layers = r["unstable_layers"].Integer();
    s.refined.push_back(p);
  }
  s.unrefined_lower = sw["unrefined_lower"].Number();
  s.others_lower = sw["others_lower"].Number();
  const Reader edge_lower = sw["edge_lower"];
  if (edge_lower.size() > static_cast<std::size_t>(std::max<int64_t>(c.edges, 0)))
    edge_lower.Fail(edge_lower.path(),
                    std::to_string(edge_lower.size()) + " values for " + std::to_string(c.edges) + " edges");
  s.edge_lower.reserve(edge_lower.size());
  for (std::size_t i = 0; i < edge_lower.size(); ++i) s.edge_lower.push_back(edge_lower.At(i).Number());
  c.pass1_witness = ReadWitness(cl["pass1_witness"]);
  c.final_witness = ReadWitness(cl["final_witness"]);
  c.cross_check = cl["cross_check"].Bool();
  const Reader sm = cl["samples"];
  c.samples.samples = sm["samples"].Integer();
  c.samples.value = sm["value"].Number();
  c.samples.edge = sm["edge"].Int();
  c.samples.t = sm["t"].Number();
  c.sample_world = sm["x_world"].Point();
  const Reader rf = cl["refinement"];
  c.refinement.t = rf["t"].Number();
  c.refinement.value = rf["value"].Number();
  c.refinement.evaluations = rf["evaluations"].Integer();
  c.refinement_world = rf["x_world"].Point();
  c.seconds = cl["seconds"].Number();
  c.search_seconds = cl["search_seconds"].Number();
  if (j.contains("local_constants")) {
    const Reader lr = root["local_constants"];
    verify::LocalConstantTiles lc;
    lc.radius = lr["radius"].Number();
    lc.tiles_total = lr["tiles_total"].Int();
    const Reader tiles = lr["tiles"];
    for (std::size_t i = 0; i < tiles.size(); ++i) lc.tiles.push_back(ReadTile(tiles.At(i)));
    out.part.local_constants = std::move(lc);
  }
  // Indices must fit the safe set the part names.
  for (int e : {s.pass1.edge, c.pass1_witness.edge, c.final_witness.edge, c.samples.edge})
    if (e < -1 || e >= c.edges)
      cl.Fail("clearance", "edge index " + std::to_string(e) + " outside the " + std::to_string(c.edges) + " edges");
  return out;
}

std::string FirstDifferenceFromRecomputed(const ParsedPart& parsed, const verify::CertificatePart& recomputed) {
  const auto comparable = [&](const verify::CertificatePart& part) {
    json j = PartToJson(part, parsed.inputs, parsed.request, parsed.job);
    json out = {{"shard", j["shard"]},
                {"center", j["center"]},
                {"center_check", j["center_check"]},
                {"clearance", j["clearance"]}};
    out["clearance"].erase("seconds");
    out["clearance"].erase("search_seconds");
    return out;
  };
  return FirstDifference(comparable(parsed.part), comparable(recomputed), "");
}

std::vector<ParsedPart> CheckOneSplit(std::vector<ParsedPart> parts) {
  if (parts.empty()) ThrowUsageError("merge needs at least one partial certificate");
  const ParsedPart& first = parts[0];
  auto inputs_json = [](const ParsedPart& p) {
    return json{{"model", p.inputs.model_sha256},
                {"architecture", p.inputs.architecture},
                {"safe_set", p.inputs.safe_set_sha256},
                {"normalization", p.inputs.normalization}};
  };
  for (const ParsedPart& p : parts) {
    const auto fail = [&](const std::string& what) {
      ThrowDataError(p.source + ": " + what + " (" + first.source + " has another); the parts are not one split");
    };
    if (p.inputs.model_sha256 != first.inputs.model_sha256) fail("model SHA-256 " + p.inputs.model_sha256);
    if (p.inputs.safe_set_sha256 != first.inputs.safe_set_sha256) fail("safe-set SHA-256 " + p.inputs.safe_set_sha256);
    if (inputs_json(p) != inputs_json(first) || p.inputs.safe_set_wkt != first.inputs.safe_set_wkt)
      fail("inputs (architecture or normalisation)");
    // The first key that differs: the request, then the job (the flags or property file).
    if (p.request != first.request) fail(FirstDifference(p.request, first.request, "request") + " differs");
    if (p.job != first.job) fail(FirstDifference(p.job, first.job, "job") + " differs");
    if (p.part.center != first.part.center) fail("centre");
    if (p.part.clearance.edges != first.part.clearance.edges) fail("edge count");
  }
  std::vector<PartShard> shards;
  for (const ParsedPart& p : parts)
    shards.push_back({p.part.clearance.shard.index, p.part.clearance.shard.count, p.source});
  CheckShardsCoverOnce(shards, "every boundary edge");
  // (std::sort: the indices are distinct; stable_sort's buffer ignores Eigen's alignment.)
  std::sort(parts.begin(), parts.end(), [](const ParsedPart& a, const ParsedPart& b) {
    return a.part.clearance.shard.index < b.part.clearance.shard.index;
  });
  // The centre check is global: every shard must have found the same.
  for (const ParsedPart& p : parts)
    if (CenterCheckJson(p.part.center_check) != CenterCheckJson(parts[0].part.center_check))
      ThrowDataError(p.source + ": centre check differs from " + parts[0].source + "; the parts are not one split");
  return parts;
}

}  // namespace diffeocert::reports
