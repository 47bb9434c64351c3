// plan --shard K/N (the shard's side) and `diffeocert merge` of partial plans
// (schema "diffeocert.partial-plan/1"): all-pairs planning split by pair over
// processes or machines, merged into the plan one run gives.
//
// A part holds its shard's pairs with every per-pair number the outputs use
// (doubles as JSON numbers, which read back exactly; NaN as null, infinities
// as "inf"/"-inf"), the shard's inverse counts, the job (the flags) and the
// request it resolved to (inputs by SHA-256 and point counts, normalisation,
// X', options). The merge checks that the parts are one split of one job,
// re-resolves the job on its inputs (checked against the request), and runs
// the single run's last stage (api/plan_job.h FinishPlan) on the merged pairs:
// the gradient-flow search, moving-goal bound, verdict, summary and outputs
// are made by the same code from the same numbers.
#include <diffeocert/api/plan_merge.h>

#include <cmath>
#include <limits>

#include <diffeocert/geometry/geodesic.h>
#include <diffeocert/planner/speed_limit.h>
#include <diffeocert/reports/certificate_json.h>
#include <diffeocert/reports/json_field_reader.h>
#include <diffeocert/reports/split_parts.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/file_io.h>
#include <diffeocert/version.h>

namespace diffeocert::api {

namespace {

using nlohmann::json;
using planner::PairResults;
constexpr const char* kPartialPlanSchema = "diffeocert.partial-plan/1";
constexpr double kInf = std::numeric_limits<double>::infinity();

json Num(double v) {
  if (std::isnan(v)) return nullptr;
  if (v == kInf) return "inf";
  if (v == -kInf) return "-inf";
  return v;
}
json Optional(const std::optional<double>& v) { return v ? Num(*v) : json(nullptr); }
json Points(const Eigen::Matrix2Xd& m) {
  json a = json::array();
  for (Eigen::Index k = 0; k < m.cols(); ++k) a.push_back({Num(m(0, k)), Num(m(1, k))});
  return a;
}

// A part's fields, with the file and field in errors; null is a NaN the plan wrote.
using Field = reports::JsonFieldReader;

json PartToJson(const PlanJob& f, const ResolvedPlan& r, const verify::EdgeShard& shard, const PairResults& res) {
  const bool whole_trajectory = r.pairs() == 1;  // plan prints t, x, z and velocity of a single pair
  json pairs = json::array();
  for (size_t q = 0; q < res.pairs.size(); ++q) {
    const Trajectory& tr = res.trajectories[q];
    json j = {{"pair", res.pairs[q]},
              {"start", {Num(tr.start_world.x()), Num(tr.start_world.y())}},
              {"goal", {Num(tr.goal_world.x()), Num(tr.goal_world.y())}},
              {"x_world", Points(tr.x_world)},
              {"max_inverse_residual", Num(tr.max_inverse_residual)},
              {"max_pushforward_residual", Num(tr.max_pushforward_residual)},
              {"path_length", Num(tr.path_length)},
              {"path_points", tr.path_points},
              {"max_speed", Num(tr.max_speed)},
              {"arrival_time", Optional(tr.arrival_time)},
              {"final_error", Num(tr.final_error)},
              {"z_distance", Num(tr.z_distance)},
              {"finite_time_arrival", Optional(tr.finite_time_arrival)},
              {"samples_outside_safe_set", res.outside[q]},
              {"first_outside", res.first_outside[q]},
              {"geodesic", Num(res.geodesic[q])}};
    if (whole_trajectory) j["z"] = Points(tr.z);
    if (whole_trajectory || f.speed_limit > 0) j["velocity_world"] = Points(tr.velocity_world);
    if (f.speed_limit > 0) {
      json lengths = json::array();
      for (Eigen::Index k = 0; k < tr.step_length.size(); ++k) lengths.push_back(Num(tr.step_length(k)));
      j["step_length"] = lengths;
    }
    if (f.closed_loop)
      j["closed_loop"] = {{"max_deviation", Num(res.deviation[q])},
                          {"steps", res.cl_steps[q]},
                          {"stop_time", Optional(res.cl_stop[q])}};
    if (f.compare_gradient_flow) {
      json path = json::array();
      for (const Eigen::Vector2d& p : res.gradient_paths[q]) path.push_back({Num(p.x()), Num(p.y())});
      j["gradient_flow"] = {{"samples_outside_x_prime", res.gradient_leaves[q]}, {"x_world", path}};
    }
    pairs.push_back(std::move(j));
  }
  json part = {{"schema", kPartialPlanSchema},
               {"tool", {{"name", "diffeocert"}, {"version", DIFFEOCERT_VERSION}}},
               {"shard", {{"index", shard.index}, {"count", shard.count}}},
               {"job", PlanJobToJson(f)},
               {"request", r.request},
               {"stats",
                {{"trajectories", res.stats.trajectories},
                 {"inverses", res.stats.inverses},
                 {"cold_fallbacks", res.stats.cold_fallbacks},
                 {"newton_iterations", res.stats.newton_iterations},
                 {"seconds", res.stats.seconds}}},
               {"pairs", pairs}};
  if (f.reproducible) reports::RemoveTimings(&part);
  return part;
}

PlanPart ReadPart(const std::string& path) {
  PlanPart p;
  p.source = path;
  try {
    p.j = json::parse(ReadFileToString(path));
  } catch (const json::exception& e) {
    ThrowDataError(path + ": not valid JSON (" + std::string(e.what()).substr(0, 100) + ")");
  }
  const Field root(p.j, p.source, "", /*null_is_nan=*/true);
  if (!p.j.is_object()) root.Fail("(top level)", "expected a JSON object");
  const std::string version = root["tool"]["version"].String();
  if (version != DIFFEOCERT_VERSION)
    root.Fail("tool.version", "made by diffeocert " + version + ", this is " + DIFFEOCERT_VERSION +
                                  " (merge parts with the tool that made them)");
  p.shard = {static_cast<int>(root["shard"]["index"].Integer()), static_cast<int>(root["shard"]["count"].Integer()),
             path};
  if (!(p.shard.count >= 1 && p.shard.index >= 1 && p.shard.index <= p.shard.count))
    root.Fail("shard", "need 1 <= index <= count (got " + std::to_string(p.shard.index) + "/" +
                           std::to_string(p.shard.count) + ")");
  root["job"];
  root["request"];
  return p;
}

// The request without where its inputs were read from (the merge may read
// them elsewhere: --model, --starts, ...); their SHA-256 and counts stay.
json WithoutPaths(json request) {
  for (const char* k : {"model", "certificate"})
    if (request.contains(k) && request[k].is_object()) request[k].erase("path");
  for (const char* k : {"starts", "goals"})
    if (request.contains(k) && request[k].is_object() && request[k].value("sha256", "") != "")
      request[k].erase("source");
  return request;
}

// One pair of a part into slot `p` of the merged results.
void ReadPair(const Field& j, const PlanJob& f, const ResolvedPlan& r, size_t p, PairResults* all) {
  Trajectory& tr = all->trajectories[p];
  tr.start_world = j["start"].Point();
  tr.goal_world = j["goal"].Point();
  const Eigen::Index G = r.goals.points.cols(), q = static_cast<Eigen::Index>(p);
  // (The trajectory's ends are the points through the normalisation and back: equal to rounding.)
  const auto near = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a - b).norm() <= 1e-9 * (1 + b.norm());
  };
  if (!near(tr.start_world, r.starts.points.col(q / G)) || !near(tr.goal_world, r.goals.points.col(q % G)))
    j.Fail("start", "pair " + std::to_string(p) + " is not " + r.PairName(p, f));
  tr.t = SampleTimes(r.options);
  tr.x_world = j["x_world"].PointList();
  if (tr.x_world.cols() != tr.t.size()) j.Fail("x_world", "expected " + std::to_string(tr.t.size()) + " samples");
  if (j.Has("z")) tr.z = j["z"].PointList();
  if (j.Has("velocity_world") || f.speed_limit > 0) {
    tr.velocity_world = j["velocity_world"].PointList();
    if (tr.velocity_world.cols() != tr.t.size())
      j.Fail("velocity_world", "expected " + std::to_string(tr.t.size()) + " samples");
  }
  tr.max_inverse_residual = j["max_inverse_residual"].Number();
  tr.max_pushforward_residual = j["max_pushforward_residual"].Number();
  tr.path_length = j["path_length"].Number();
  tr.path_points = j["path_points"].Integer();
  tr.max_speed = j["max_speed"].Number();
  tr.arrival_time = j["arrival_time"].OptionalNumber();
  tr.final_error = j["final_error"].Number();
  tr.z_distance = j["z_distance"].Number();
  tr.finite_time_arrival = j["finite_time_arrival"].OptionalNumber();
  all->outside[p] = j["samples_outside_safe_set"].Integer();
  all->first_outside[p] = static_cast<int>(j["first_outside"].Integer());
  // Every sample against the safe set, re-checked (docs/trust-model.md): a
  // plan safe by its certificate has each one inside, and the counts a plan
  // without one reports are the merge's own.
  if (r.set) {
    int64_t outside = 0;
    int first = -1;
    for (Eigen::Index k = 0; k < tr.x_world.cols(); ++k)
      if (r.set->Locate(tr.x_world.col(k)) != geometry::Location::kInside) {
        if (r.cert) {
          const Field sample = j["x_world"].At(static_cast<size_t>(k));
          sample.Fail(sample.path(),
                      "pair " + std::to_string(p) + " sample " + std::to_string(k) + " (" +
                          std::to_string(tr.x_world(0, k)) + ", " + std::to_string(tr.x_world(1, k)) +
                          ") is not inside the safe set " + r.set->source() +
                          ": an edited or stale part (every sample of a plan safe by its certificate is)");
        }
        if (first < 0) first = static_cast<int>(k);
        ++outside;
      }
    if (outside != all->outside[p] || first != all->first_outside[p])
      j["samples_outside_safe_set"].Fail(j["samples_outside_safe_set"].path(),
                                         "pair " + std::to_string(p) + ": the part says " +
                                             std::to_string(all->outside[p]) + " samples outside the safe set, its " +
                                             "samples give " + std::to_string(outside) + ": an edited or stale part");
  }
  all->geodesic[p] = j["geodesic"].Number();
  // The flow's clock re-timed here, as plan does (each step's time is at
  // least its chord / V whatever the part's velocities and lengths say).
  if (f.speed_limit > 0) {
    const Field lengths = j["step_length"];
    tr.step_length.resize(tr.t.size());
    if (lengths.size() != static_cast<size_t>(tr.t.size()))
      lengths.Fail(lengths.path(), "expected " + std::to_string(tr.t.size()) + " step lengths");
    for (Eigen::Index k = 0; k < tr.t.size(); ++k) {
      const Field l = lengths.At(static_cast<size_t>(k));
      tr.step_length(k) = l.Number();
      if (!(tr.step_length(k) >= 0) || !std::isfinite(tr.step_length(k))) l.Fail(l.path(), "expected a length >= 0");
    }
    planner::LimitSpeed(f.speed_limit, &tr);
  }
  if (f.closed_loop) {
    const Field cl = j["closed_loop"];
    all->deviation[p] = cl["max_deviation"].Number();
    all->cl_steps[p] = cl["steps"].Integer();
    all->cl_stop[p] = cl["stop_time"].OptionalNumber();
  }
  if (f.compare_gradient_flow) {
    const Field g = j["gradient_flow"];
    all->gradient_leaves[p] = g["samples_outside_x_prime"].Integer();
    const Eigen::Matrix2Xd path = g["x_world"].PointList();
    for (Eigen::Index k = 0; k < path.cols(); ++k) all->gradient_paths[p].push_back(path.col(k));
  }
}

}  // namespace

PlanShardOutcome RunPlanShard(const PlanJob& job, const verify::EdgeShard& shard) {
  if (!job.goal_path.empty())
    ThrowUsageError("--shard: a --goal-path plan is one trajectory; there are no pairs to split");
  const ResolvedPlan r = ResolvePlan(job);
  if (job.closed_loop && r.sphere_graph)
    ThrowUsageError(
        "--shard: the sphere-world feedback (--closed-loop) is not kept in partial plans, whose samples "
        "the merge re-checks: run it without --shard");
  if (job.closed_loop && job.speed_limit > 0)
    ThrowUsageError(
        "--shard: --closed-loop with --speed-limit runs the closed loop on the re-timed paths, which the merge "
        "re-times: run it without --shard");
  const std::vector<Eigen::Index> mine = ShardPairs(r.pairs(), shard);
  // --speed-limit: a part holds the flow's trajectories with their velocity,
  // and the merge re-times them (planner::LimitSpeed), so that the clock is
  // the merge's own and the merged plan the single run's.
  PlanJob flow = job;
  flow.speed_limit = 0;
  const PairResults res = RunPlan(flow, r, mine);
  return {PartToJson(job, r, shard, res), mine.size(), r.pairs()};
}

bool ArePlanParts(const std::vector<std::string>& parts) {
  // The first part's kind against every other's; a file that is not JSON is
  // left to the merge of its kind to name.
  std::string plan_part, other_part, other_schema;
  for (const std::string& path : parts) {
    json j;
    try {
      j = json::parse(ReadFileToString(path));
    } catch (const json::exception&) {
      if (other_part.empty()) other_part = path, other_schema = "not JSON";
      continue;
    }
    const std::string schema =
        j.is_object() && j.contains("schema") && j["schema"].is_string() ? j["schema"].get<std::string>() : "no schema";
    if (schema == kPartialPlanSchema) {
      if (plan_part.empty()) plan_part = path;
    } else if (other_part.empty()) {
      other_part = path;
      other_schema = schema;
    }
  }
  if (!plan_part.empty() && !other_part.empty())
    ThrowDataError(other_part + ": " + other_schema + ", not a partial plan like " + plan_part +
                   "; merge the parts of one run (all partial certificates or all partial plans)");
  return !plan_part.empty();
}

PlanParts ReadPlanParts(const std::vector<std::string>& paths, const PlanMergeInputs& mf, bool reproducible) {
  PlanParts out;
  std::vector<PlanPart>& parts = out.parts;
  for (const std::string& path : paths) parts.push_back(ReadPart(path));
  // One split of one job: the same job and request (the first key that
  // differs is named), every shard once.
  const PlanPart& first = parts.front();
  for (const PlanPart& p : parts) {
    for (const char* section : {"job", "request"}) {
      const std::string key = reports::FirstDifference(p.j.at(section), first.j.at(section), section);
      if (!key.empty())
        ThrowDataError(p.source + ": " + key + " differs (" + first.source +
                       " has another); the parts are not one split");
    }
  }
  std::vector<reports::PartShard> shards;
  for (const PlanPart& p : parts) shards.push_back(p.shard);
  reports::CheckShardsCoverOnce(shards, "every start-goal pair");

  // The job on the inputs it names (or the flags'), resolved as `plan`
  // resolves it and checked against the parts' request.
  PlanJob& f = out.job;
  f = PlanJobFromJson(first.j.at("job"), first.source);
  if (!mf.model.empty()) f.model = mf.model;
  if (!mf.certificate.empty()) {
    if (f.certificate.empty()) ThrowUsageError("--certificate: the parts were planned without a certificate");
    f.certificate = mf.certificate;
  }
  if (!mf.safe_set.empty()) {
    if (f.safe_set.empty()) ThrowUsageError("--safe-set: the parts were planned without --safe-set");
    f.safe_set = mf.safe_set;
  }
  if (!mf.starts.empty()) {
    if (f.starts.empty()) ThrowUsageError("--starts: the parts were planned without a starts file");
    f.starts = mf.starts;
  }
  if (!mf.goals.empty()) {
    if (f.goals.empty()) ThrowUsageError("--goals: the parts were planned without a goals file");
    f.goals = mf.goals;
  }
  f.reproducible = f.reproducible || reproducible;
  return out;
}

PlanOutcome MergePlanParts(const PlanParts& read, const PlanOutputs& outputs) {
  const std::vector<PlanPart>& parts = read.parts;
  const PlanPart& first = parts.front();
  const PlanJob& f = read.job;
  const ResolvedPlan r = ResolvePlan(f);
  const std::string key =
      reports::FirstDifference(WithoutPaths(r.request), WithoutPaths(first.j.at("request")), "request");
  if (!key.empty())
    ThrowDataError(first.source + ": " + key + ": the parts' job resolves to another request here (an input changed?)");

  // The pairs, each where a single run has it.
  const size_t P = r.pairs();
  PairResults all;
  all.Resize(P);
  for (size_t p = 0; p < P; ++p) all.pairs[p] = static_cast<Eigen::Index>(p);
  for (const PlanPart& part : parts) {
    const Field root(part.j, part.source, "", /*null_is_nan=*/true);
    const std::vector<Eigen::Index> mine = ShardPairs(P, {part.shard.index, part.shard.count});
    const Field pairs = root["pairs"];
    if (pairs.size() != mine.size())
      root.Fail("pairs", std::to_string(pairs.size()) + " pairs, shard " + std::to_string(part.shard.index) + "/" +
                             std::to_string(part.shard.count) + " of " + std::to_string(P) + " has " +
                             std::to_string(mine.size()));
    for (size_t q = 0; q < mine.size(); ++q) {
      const Field pair = pairs.At(q);
      if (pair["pair"].Integer() != mine[q])
        pair.Fail("pair", "expected pair " + std::to_string(mine[q]) +
                              " (pair p is in block p / K, block b in shard b % N + 1)");
      ReadPair(pair, f, r, static_cast<size_t>(mine[q]), &all);
    }
    const Field s = root["stats"];
    PlanStats stats;
    stats.trajectories = s["trajectories"].Integer();
    stats.inverses = s["inverses"].Integer();
    stats.cold_fallbacks = s["cold_fallbacks"].Integer();
    stats.newton_iterations = s["newton_iterations"].Integer();
    if (s.Has("seconds")) stats.seconds = s["seconds"].Number();
    all.stats.Add(stats);
  }
  if (r.set && !r.moving && P > 0) geometry::VisibilityGraph::Fits(*r.set, &all.geodesic_skipped);  // as each shard
  return FinishPlan(f, r, all, outputs);
}

}  // namespace diffeocert::api
