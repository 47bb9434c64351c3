// The plan job (api/plan_job.h). With a certificate, the model (SHA-256),
// normalisation, centre and radius come from it, the radius is re-proved
// about its centre, every start and goal must be proved in X' (rounding
// bounded), and the trajectories are then safe by Thm 1 ("safe_by":
// "certificate"); without one, every sample is checked against the safe set
// (when one is given) and a sample outside fails the plan (exit 1).
#include <diffeocert/api/plan_job.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <sstream>

#include <diffeocert/api/model_normalization.h>
#include <diffeocert/geometry/erosion.h>
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/planner/speed_limit.h>
#include <diffeocert/reports/certificate_json.h>
#include <diffeocert/reports/certificate_reader.h>
#include <diffeocert/reports/svg_plot.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/file_io.h>
#include <diffeocert/src/load_map.h>
#include <diffeocert/src/parse_number.h>
#include <diffeocert/src/points_io.h>
#include <diffeocert/src/sha256.h>
#include <diffeocert/verify/boundary_clearance.h>
#include <diffeocert/verify/certificate.h>
#include <diffeocert/verify/certified_set.h>
#include <diffeocert/verify/coverage.h>
#include <diffeocert/verify/gradient_flow.h>
#include <diffeocert/verify/moving_goal.h>
#include <diffeocert/verify/sphere_world_certificate.h>

namespace diffeocert::api {

namespace {

using planner::PairResults;

// As cli/cli_support.h's: "X,Y" -> a point, Error(kUsage) naming the flag.
Eigen::Vector2d ParsePoint2(const std::string& text, const std::string& flag) {
  const std::vector<double> v = ParseNumberList(text, flag);
  if (v.size() != 2) ThrowUsageError(flag + ": expected two numbers X,Y");
  return Eigen::Vector2d(v[0], v[1]);
}
nlohmann::json ToJson(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }
nlohmann::json PointsToJson(const Eigen::MatrixXd& columns) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index i = 0; i < columns.cols(); ++i) out.push_back(ToJson(columns.col(i)));
  return out;
}

std::string Num(double v, int precision = 6) { return FormatNumber(v, precision); }

std::string PointText(const Eigen::Vector2d& p) { return "(" + Num(p.x(), 10) + ", " + Num(p.y(), 10) + ")"; }

NamedPoints FlagPoint(const std::string& text, const std::string& flag) {
  const Eigen::Vector2d p = ParsePoint2(text, flag);
  if (!p.allFinite()) ThrowDataError(flag + " " + text + ": malformed point (non-finite coordinate)");
  return {Eigen::Matrix2Xd(p), {flag + " " + PointText(p)}};
}

NamedPoints FilePoints(const std::string& path) {
  const PointBatch p = ReadPoints(path, 2);
  if (p.cols() == 0) ThrowDataError(path + ": no points");
  NamedPoints out{p, {}};
  for (Eigen::Index i = 0; i < p.cols(); ++i)
    out.names.push_back(path + ": point " + std::to_string(i) + " " + PointText(p.col(i)));
  return out;
}

std::string ResolveModelPath(const std::string& recorded, const std::string& certificate_path) {
  namespace fs = std::filesystem;
  if (recorded == "shear" || fs::exists(recorded)) return recorded;
  // certify records the path it was given; try it relative to the certificate too.
  const fs::path beside = fs::path(certificate_path).parent_path() / recorded;
  if (fs::path(recorded).is_relative() && fs::exists(beside)) return beside.string();
  return recorded;  // ReadFileToString names it as missing
}

// The shortest text that reads back to the same double.
void AppendNumber(std::string* out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  out->append(buf, r.ptr);
}

nlohmann::json OptionalNumber(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}
nlohmann::json FiniteOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }
nlohmann::json Vec(const Eigen::Vector2d& v) { return {v.x(), v.y()}; }

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::vector<std::vector<Eigen::Vector2d>> Rings(const geometry::PolygonWithHoles& p) {
  std::vector<std::vector<Eigen::Vector2d>> rings;
  rings.push_back(p.outer.vertices);
  for (const auto& h : p.holes) rings.push_back(h.vertices);
  return rings;
}

// The figure: safe set, X' boundary, trajectories, starts and goals, axes in world units.
struct Figure {
  std::optional<geometry::SafeSet> safe_set;
  std::vector<Eigen::Vector2d> x_prime;
  std::vector<const Trajectory*> trajectories;
  std::vector<std::vector<Eigen::Vector2d>> gradient_paths;  // black: the gradient flow
  std::vector<Eigen::Vector2d> goal_path;
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> natural_arrows, gradient_arrows;
  std::optional<verify::FlowWitness> witness;
  std::string title;
  size_t total_pairs = 0;
};

std::string RenderFigure(const Figure& f) {
  // Data box: the safe set's, else everything drawn, with a margin.
  Eigen::Vector2d lo(INFINITY, INFINITY), hi(-INFINITY, -INFINITY);
  auto grow = [&](const Eigen::Vector2d& p) {
    if (!p.allFinite()) return;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  };
  if (f.safe_set) {
    const geometry::Box b = f.safe_set->BoundingBox();
    grow(b.lo);
    grow(b.hi);
  } else {
    for (const auto& p : f.x_prime) grow(p);
    for (const Trajectory* t : f.trajectories)
      for (Eigen::Index k = 0; k < t->x_world.cols(); ++k) grow(t->x_world.col(k));
    for (const auto& path : f.gradient_paths)
      for (const auto& p : path) grow(p);
  }
  if (!(hi.x() > lo.x()) || !(hi.y() > lo.y())) {
    lo -= Eigen::Vector2d::Ones();
    hi += Eigen::Vector2d::Ones();
  }
  const Eigen::Vector2d margin = 0.04 * (hi - lo);
  lo -= margin;
  hi += margin;
  namespace svg = reports::svg;
  svg::PlotOptions po;
  po.title = f.title;
  po.equal_aspect = true;
  po.id = "plan";
  svg::Plot plot({"x (world units)", lo.x(), hi.x()}, {"y (world units)", lo.y(), hi.y()}, po);
  auto pts = [](const auto& list) {
    std::vector<svg::Point> out;
    out.reserve(list.size());
    for (const Eigen::Vector2d& p : list) out.push_back({p.x(), p.y()});
    return out;
  };
  auto style = [](const std::string& stroke, const std::string& fill, double width, double opacity = 1.0,
                  const std::string& dash = "") {
    svg::Style s;
    s.stroke = stroke;
    s.fill = fill;
    s.stroke_width = width;
    s.stroke_opacity = opacity;
    s.dash = dash;
    return s;
  };
  if (f.safe_set) {
    const svg::Style s = style("#1f2328", "#e6f4ea", 1.5);
    for (const auto& p : f.safe_set->polygons()) {
      std::vector<std::vector<svg::Point>> rings;
      for (const auto& ring : Rings(p)) rings.push_back(pts(ring));
      plot.Rings(rings, s, "safe-set");
    }
    plot.LegendPatch("safe set", s);
  }
  if (!f.x_prime.empty()) {
    const svg::Style s = style("#cf222e", "none", 1.5);
    std::vector<svg::Point> ring = pts(f.x_prime);
    ring.push_back(ring.front());
    plot.Polyline(ring, s, "x-prime");
    plot.LegendLine("boundary of X'", s);
  }
  static const char* kColors[] = {"#0969da", "#1a7f37", "#8250df", "#bf3989",
                                  "#bc4c00", "#0550ae", "#116329", "#6639ba"};
  const bool many = f.trajectories.size() > 16;
  for (size_t i = 0; i < f.trajectories.size(); ++i) {
    const Trajectory* t = f.trajectories[i];
    std::vector<svg::Point> line;
    for (Eigen::Index k = 0; k < t->x_world.cols(); ++k) line.push_back({t->x_world(0, k), t->x_world(1, k)});
    plot.Polyline(line, style(many ? "#0969da" : kColors[i % 8], "none", many ? 0.7 : 1.4, many ? 0.45 : 1.0),
                  "trajectory");
  }
  if (!f.trajectories.empty()) plot.LegendLine("natural gradient flow", style("#0969da", "none", 1.4));
  for (const auto& path : f.gradient_paths) plot.Polyline(pts(path), style("#1f2328", "none", 1.2), "gradient-flow");
  if (!f.gradient_paths.empty()) plot.LegendLine("gradient flow", style("#1f2328", "none", 1.2));
  if (!f.goal_path.empty()) {
    const svg::Style s = style("#bc4c00", "none", 1.4, 1.0, "4 3");
    plot.Polyline(pts(f.goal_path), s, "goal-path");
    plot.LegendLine("goal path x*(t)", s);
  }
  // Boundary field arrows, scaled to a common length in the figure (equal
  // aspect: the head is drawn in data units).
  auto arrows = [&](const auto& list, const char* color, const char* css) {
    const double len = 0.035 * (hi - lo).maxCoeff(), head = 0.35 * len;
    for (const auto& [at, v] : list) {
      if (!(v.norm() > 0)) continue;
      const Eigen::Vector2d d = v.normalized(), tip = at + len * d, n(-d.y(), d.x());
      const Eigen::Vector2d l = tip - head * d + 0.5 * head * n, r = tip - head * d - 0.5 * head * n;
      plot.Polyline({{at.x(), at.y()}, {tip.x(), tip.y()}}, style(color, "none", 1.0), css);
      plot.Polyline({{l.x(), l.y()}, {tip.x(), tip.y()}, {r.x(), r.y()}}, style(color, "none", 1.0), css);
    }
  };
  arrows(f.natural_arrows, "#0969da", "natural-arrow");
  arrows(f.gradient_arrows, "#1f2328", "gradient-arrow");
  // Starts and goals (each once).
  std::vector<Eigen::Vector2d> starts, goals;
  auto add_unique = [](std::vector<Eigen::Vector2d>* v, const Eigen::Vector2d& p) {
    for (const auto& q : *v)
      if (q == p) return;
    v->push_back(p);
  };
  for (const Trajectory* t : f.trajectories) {
    add_unique(&starts, t->start_world);
    add_unique(&goals, t->goal_world);
  }
  const svg::Style start_style = style("#ffffff", "#0969da", 1.0), goal_style = style("#bc4c00", "none", 2.0);
  for (const auto& s : starts) plot.Marker({s.x(), s.y()}, svg::Shape::kCircle, 6, start_style, "start");
  for (const auto& g : goals) plot.Marker({g.x(), g.y()}, svg::Shape::kCross, 9, goal_style, "goal");
  if (!starts.empty()) plot.LegendMarker("start", svg::Shape::kCircle, start_style);
  if (!goals.empty()) plot.LegendMarker("goal", svg::Shape::kCross, goal_style);
  if (f.witness) {
    const svg::Style w = style("#cf222e", "#cf222e", 1.0);
    const Eigen::Vector2d b = f.witness->boundary_world, g = f.witness->goal_world;
    plot.Marker({b.x(), b.y()}, svg::Shape::kSquare, 8, w, "witness");
    plot.Label({b.x(), b.y()}, "outward " + Num(f.witness->outward), "#cf222e");
    plot.Marker({g.x(), g.y()}, svg::Shape::kTriangle, 9, w, "witness-goal");
    plot.LegendMarker("gradient-flow witness", svg::Shape::kSquare, w);
    plot.LegendMarker("witness goal", svg::Shape::kTriangle, w);
  }
  return plot.Render();
}

std::string Exact(double v) { return Num(v, 17); }

// plan --certificate re-proves what it plans by (docs/trust-model.md): the
// safe set against its source where that can be read, the centre against its
// centre point, the centre's preimage and the boundary proof itself (the
// exact sweep without the search: 0.01-0.2 s on the shipped and paper-size
// models); it plans only when the certificate's radius is proved now.
void ReproveCertificate(const std::string& path, const reports::PlanningCertificate& c, const DiffeoMap& map,
                        const verify::MapEnclosure& enclosure, const Normalization& n, const geometry::SafeSet& set,
                        ResolvedPlan* r) {
  std::optional<geometry::SafeSet> source;
  if (c.safe_set_source == "scenario:corridor")
    source = geometry::SafeSet::Corridor();
  else if (std::filesystem::is_regular_file(c.safe_set_source))
    source = geometry::SafeSet::ReadFile(c.safe_set_source);
  // A certificate for a robot of radius rho speaks for its source eroded by rho.
  if (source && c.robot_radius && *c.robot_radius > 0) source = geometry::ErodeSafeSet(*source, *c.robot_radius).set;
  if (source && Sha256Hex(source->ToWkt()) != c.safe_set_sha256)
    ThrowDataError(path + ": safe_set: not the safe set its source " + c.safe_set_source +
                   " holds (the SHA-256 of its WKT differs): an edited or stale certificate");
  r->safe_set_reread = source.has_value();
  verify::CertifyRequest q;
  q.map = &map;
  q.safe_set = &set;
  q.normalization = n;
  if (c.center_point_world) {
    q.center_point_world = c.center_point_world;
    const Eigen::Vector2d z = verify::CenterOf(q);
    if (z != c.center)
      ThrowDataError(path + ": center: " + PointText(c.center) + " is not g(center_point) = " + PointText(z) +
                     ": an edited or stale certificate");
  } else {
    q.center = c.center;
  }
  verify::ClearanceOptions options = verify::ClearanceOptionsOf(q);
  options.run_search = false;  // the proof alone: the search only cross-checks it
  options.full_search = false;
  // A sphere world (docs/sphere-worlds.md): each disk's hole, the disks' own
  // condition (3) first, then the boundary proof over the rings assigned to
  // the exterior only (the holes with a disk map inside it, not outside B).
  std::vector<verify::HoleRef> holes;
  std::optional<geometry::SafeSet> exterior;
  const std::string sphere_source = path + ": properties.sphere_world";
  if (c.sphere_world) {
    holes = verify::AssignDisksToHoles(set, *c.sphere_world, sphere_source);
    verify::RefuseInvalidDisks(*c.sphere_world, c.center, c.radius, sphere_source);
    exterior = verify::ExteriorRings(set, holes);
  }
  const verify::ClearanceResult b =
      verify::BoundaryClearance(enclosure, exterior ? *exterior : set, n, c.center, options);
  if (!(b.proved && c.radius <= b.lower_bound))
    ThrowDataError(path + ": radius: " + Exact(c.radius) + " is not proved now: the boundary proof about the " +
                   "certificate's centre gives r >= " + Exact(b.proved ? b.lower_bound : 0.0) + " on its model and " +
                   (exterior ? "the safe set's rings assigned to the exterior" : "safe set") +
                   " (an edited or stale certificate)");
  if (c.sphere_world) {
    verify::SphereWorldRequest request;
    request.world = *c.sphere_world;
    request.source = sphere_source;
    const verify::SphereWorldResult s = verify::ProveSphereWorld(enclosure, set, n, request, holes, c.center, c.radius);
    for (size_t i = 0; i < s.disks.size(); ++i)
      if (s.disks[i].inside.status != verify::Verdict::kCertified)
        ThrowDataError(sphere_source + ".disks[" + std::to_string(i) + "].radius: " + Exact(s.disks[i].disk.radius) +
                       " is not proved now: " + s.disks[i].inside.detail + " (an edited or stale certificate)");
    if (s.status != verify::Verdict::kCertified)
      ThrowDataError(sphere_source + ".disks: not proved now: " +
                     (s.disjoint.status != verify::Verdict::kCertified ? s.disjoint.detail : s.explanation) +
                     " (an edited or stale certificate)");
    r->sphere_world = c.sphere_world;
    r->reproved_min_disk_gap = s.min_gap;
  }
  const verify::CenterCheck cc = verify::CheckCenterPreimage(enclosure, set, n, c.center, c.center_point_world);
  if (cc.status != verify::CenterCheck::Status::kInside)
    ThrowDataError(path + ": center: its preimage is not proved inside the safe set now (" + cc.detail + ")");
  r->reproved_lower_bound = b.lower_bound;
}

}  // namespace

nlohmann::json PlanJobToJson(const PlanJob& f) {
  const PlanOptions& o = f.options;
  nlohmann::json j = {{"certificate", f.certificate},
                      {"model", f.model},
                      {"scenario", f.scenario},
                      {"safe_set", f.safe_set},
                      {"start", f.start},
                      {"goal", f.goal},
                      {"starts", f.starts},
                      {"goals", f.goals},
                      {"goal_path", f.goal_path},
                      {"center", f.center},
                      {"radius", f.radius},
                      {"flow", f.flow},
                      {"goal_speed_bound", f.goal_speed_bound},
                      {"cold_inverse", f.cold_inverse},
                      {"closed_loop", f.closed_loop},
                      {"skip_outside", f.skip_outside},
                      {"compare_gradient_flow", f.compare_gradient_flow},
                      {"reproducible", f.reproducible},
                      {"svg_max_trajectories", f.svg_max_trajectories},
                      {"lambda", o.lambda},
                      {"t_final", o.t_final},
                      {"samples", o.samples},
                      {"arrival_tolerance", o.arrival_tolerance},
                      {"path_chord", o.path_chord_relative},
                      {"integration_tolerance", f.integration.absolute_tolerance},
                      {"input_scale", f.input_scale},
                      {"input_offset", f.input_offset}};
  // Only when set, so that the parts of every other plan keep their bytes.
  if (f.navigation_exponent != PlanJob::kDefaultNavigationExponent) j["navigation_exponent"] = f.navigation_exponent;
  if (f.speed_limit > 0) j["speed_limit"] = f.speed_limit;
  return j;
}

PlanJob PlanJobFromJson(const nlohmann::json& j, const std::string& source) {
  PlanJob f;
  std::string key;
  try {
    if (!j.is_object()) throw std::invalid_argument("expected an object");
    auto get = [&](const char* k, auto* v) {
      key = k;
      if (!j.contains(k)) throw std::invalid_argument("missing");
      *v = j.at(k).get<std::remove_pointer_t<decltype(v)>>();
    };
    get("certificate", &f.certificate);
    get("model", &f.model);
    get("scenario", &f.scenario);
    get("safe_set", &f.safe_set);
    get("start", &f.start);
    get("goal", &f.goal);
    get("starts", &f.starts);
    get("goals", &f.goals);
    get("goal_path", &f.goal_path);
    get("center", &f.center);
    get("radius", &f.radius);
    get("flow", &f.flow);
    get("goal_speed_bound", &f.goal_speed_bound);
    get("cold_inverse", &f.cold_inverse);
    get("closed_loop", &f.closed_loop);
    get("skip_outside", &f.skip_outside);
    get("compare_gradient_flow", &f.compare_gradient_flow);
    get("reproducible", &f.reproducible);
    get("svg_max_trajectories", &f.svg_max_trajectories);
    get("lambda", &f.options.lambda);
    get("t_final", &f.options.t_final);
    get("samples", &f.options.samples);
    get("arrival_tolerance", &f.options.arrival_tolerance);
    get("path_chord", &f.options.path_chord_relative);
    get("integration_tolerance", &f.integration.absolute_tolerance);
    if (j.contains("navigation_exponent")) get("navigation_exponent", &f.navigation_exponent);
    if (j.contains("speed_limit")) {
      get("speed_limit", &f.speed_limit);
      if (!(f.speed_limit > 0 && std::isfinite(f.speed_limit)))
        throw std::invalid_argument("must be a finite number > 0 (world units per second)");
    }
    get("input_scale", &f.input_scale);
    get("input_offset", &f.input_offset);
  } catch (const std::exception& e) {
    ThrowDataError(source + ": job" + (key.empty() ? "" : "." + key) + ": " +
                   (dynamic_cast<const nlohmann::json::exception*>(&e) ? "wrong type" : e.what()));
  }
  if (f.scenario != "" && f.scenario != "corridor")
    ThrowDataError(source + ": job.scenario: unknown '" + f.scenario + "'");
  return f;
}

std::string ResolvedPlan::PairName(size_t p, const PlanJob& f) const {
  const size_t G = moving ? 1 : static_cast<size_t>(goals.points.cols());
  return "pair " + std::to_string(p) + " (" + starts.names[p / G] + " -> " +
         (moving ? "goal path " + f.goal_path : goals.names[p % G]) + ")";
}

std::vector<Eigen::Index> ShardPairs(size_t pairs, const verify::EdgeShard& shard) {
  ThrowUnlessValid(shard);
  const Eigen::Index P = static_cast<Eigen::Index>(pairs), K = PairBlockSize(P);
  std::vector<Eigen::Index> out;
  for (Eigen::Index b = shard.index - 1; b * K < P; b += shard.count)
    for (Eigen::Index p = b * K; p < std::min(P, (b + 1) * K); ++p) out.push_back(p);
  return out;
}

namespace {

// The resolved request: what every part of one split must share and what the
// merge re-resolves from the job to check that its inputs are the parts'.
nlohmann::json PlanRequestJson(const PlanJob& f, const ResolvedPlan& r, const std::string& starts_sha,
                               const std::string& goals_sha, Eigen::Index starts_read, Eigen::Index goals_read) {
  using nlohmann::json;
  const PlanOptions& o = r.options;
  auto points = [](const std::string& file, const std::string& flag, const std::string& sha, Eigen::Index read,
                   const NamedPoints& kept) {
    return json{
        {"source", file.empty() ? flag : file}, {"sha256", sha}, {"points", read}, {"kept", kept.points.cols()}};
  };
  json j;
  j["model"] = {{"path", r.model_path}, {"sha256", r.model_sha256}};
  j["certificate"] = r.cert ? json{{"path", f.certificate}, {"sha256", r.certificate_sha256}} : json(nullptr);
  j["normalization"] = {{"scale", ToJson(r.normalization.scale)}, {"offset", ToJson(r.normalization.offset)}};
  j["safe_set"] = r.set ? json(Sha256Hex(r.set->ToWkt())) : json(nullptr);
  j["center"] = r.center ? json{r.center->x(), r.center->y()} : json(nullptr);
  j["radius"] = r.radius ? json(*r.radius) : json(nullptr);
  j["starts"] = points(f.starts, f.start, starts_sha, starts_read, r.starts);
  j["goals"] = r.moving ? json{{"goal_path", f.goal_path}} : points(f.goals, f.goal, goals_sha, goals_read, r.goals);
  j["pairs"] = r.pairs();
  j["options"] = {{"flow", FlowName(o.flow)},
                  {"lambda", o.lambda},
                  {"t_final", o.t_final},
                  {"samples", o.samples},
                  {"warm_start", o.warm_start},
                  {"arrival_tolerance", o.arrival_tolerance},
                  {"arrival_bisections", o.arrival_bisections},
                  {"path_chord_relative", o.path_chord_relative},
                  {"path_refinement_rounds", o.path_refinement_rounds},
                  {"inverse",
                   {{"splitting_iterations", o.inverse.splitting_iterations},
                    {"newton_iterations", o.inverse.newton_iterations},
                    {"tolerance", o.inverse.tolerance},
                    {"warm_start_iterations", o.inverse.warm_start_iterations}}},
                  {"integration",
                   {{"absolute_tolerance", f.integration.absolute_tolerance},
                    {"relative_tolerance", f.integration.relative_tolerance},
                    {"initial_step", f.integration.initial_step},
                    {"max_steps", f.integration.max_steps}}},
                  {"closed_loop", f.closed_loop},
                  {"compare_gradient_flow", f.compare_gradient_flow},
                  {"skip_outside", f.skip_outside}};
  return j;
}

}  // namespace

ResolvedPlan ResolvePlan(const PlanJob& flags) {
  PlanJob copy = flags;
  PlanJob* f = &copy;
  ResolvedPlan r;
  PlanOptions& opt = r.options;
  opt = f->options;
  opt.flow = ParseFlow(f->flow);
  opt.warm_start = !f->cold_inverse;
  f->integration.relative_tolerance = f->integration.absolute_tolerance;
  ThrowUnlessValid(opt);
  ThrowUnlessValid(f->integration);
  r.integration = f->integration;
  const bool moving = r.moving = !f->goal_path.empty();
  if (moving && opt.flow != Flow::kNaturalGradient)
    ThrowUsageError("plan: --goal-path needs --flow natural-gradient (Thm 2)");
  if (moving ? f->start.empty() : (f->start.empty() == f->starts.empty() || f->goal.empty() == f->goals.empty()))
    ThrowUsageError(moving ? "plan: --goal-path needs --start X,Y"
                           : "plan: need --start X,Y or --starts FILE, and --goal X,Y or --goals FILE");
  if (f->goal_speed_bound < 0 || !std::isfinite(f->goal_speed_bound))
    ThrowUsageError("plan: --goal-speed-bound must be a number >= 0");
  if (f->svg_max_trajectories < 1) ThrowUsageError("plan: --svg-max-trajectories must be >= 1");
  if (f->speed_limit != 0) {
    if (!(f->speed_limit > 0 && std::isfinite(f->speed_limit)))
      ThrowUsageError("plan: --speed-limit must be a finite number > 0 (world units per second)");
    // The scaled flow has the flow's orbits only for a fixed goal, and the
    // gradient-flow comparison runs on the flow's own clock.
    const char* flag = moving ? "--goal-path" : f->compare_gradient_flow ? "--compare-gradient-flow" : nullptr;
    if (flag)
      ThrowUsageError(std::string("plan: --speed-limit re-times the planned paths of a fixed goal; drop ") + flag +
                      " or --speed-limit");
  }

  // ---- model, normalisation, safe set, X' -------------------------
  std::optional<reports::PlanningCertificate>& cert = r.cert;
  std::string& model_path = r.model_path;
  model_path = f->model;
  Normalization& n = r.normalization;
  std::optional<geometry::SafeSet>& set = r.set;
  std::optional<Eigen::Vector2d>& center = r.center;
  std::optional<double>& radius = r.radius;
  if (!f->certificate.empty()) {
    if (!f->input_scale.empty() || !f->input_offset.empty() || !f->scenario.empty() || !f->safe_set.empty() ||
        !f->center.empty() || !f->radius.empty())
      ThrowUsageError(
          "plan: --certificate brings the normalisation, safe set, centre and radius; "
          "drop --input-scale/--input-offset/--scenario/--safe-set/--center/--radius");
    const std::string text = ReadFileToString(f->certificate);
    r.certificate_sha256 = Sha256Hex(text);
    cert = reports::ParsePlanningCertificate(text, f->certificate);
    if (cert->verdict != "certified")
      throw Error(cert->verdict == "violated" ? ExitCode::kViolated : ExitCode::kInconclusive,
                  f->certificate + ": verdict is " + cert->verdict +
                      ", not certified: X' is not proved safe, so no plan is safe by it");
    if (model_path.empty()) model_path = ResolveModelPath(cert->model_path, f->certificate);
    const std::string by_cert = "certificate " + f->certificate;
    r.sources = {f->model.empty() ? by_cert + " (model.path)" : "--model", by_cert, by_cert + " (safe_set.wkt)",
                 by_cert, by_cert};
    if (model_path == "shear" || cert->model_path == "shear") {
      if (model_path != cert->model_path)
        ThrowDataError(model_path + ": the certificate " + f->certificate + " is for the model " + cert->model_path);
    } else {
      const std::string sha = Sha256Hex(ReadFileToString(model_path));
      if (sha != cert->model_sha256)
        ThrowDataError(model_path + ": SHA-256 " + sha + " does not match the certificate " + f->certificate + " (" +
                       cert->model_sha256 + ")");
    }
    n = cert->normalization;
    set = geometry::SafeSet::ParseWkt(cert->safe_set_wkt, f->certificate + ": safe_set.wkt");
    if (Sha256Hex(set->ToWkt()) != cert->safe_set_sha256)
      ThrowDataError(f->certificate + ": safe_set.sha256 does not match safe_set.wkt");
    center = cert->center;
    radius = cert->radius;
    // Flows that have no sphere-world form: refused before any proof.
    if (cert->sphere_world) {
      const char* flag = moving                        ? "--goal-path"
                         : f->compare_gradient_flow    ? "--compare-gradient-flow"
                         : opt.flow == Flow::kGradient ? "--flow gradient"
                                                       : nullptr;
      if (flag)
        ThrowUsageError(std::string("plan: ") + flag + " has no sphere-world form, and the certificate " +
                        f->certificate + " is for a sphere world (properties.sphere_world): drop " + flag);
    }
  } else {
    if (model_path.empty()) ThrowUsageError("plan: need --model (or --certificate)");
    Normalization fallback = Normalization::Identity(2);
    r.sources.model = "--model";
    if (f->scenario == "corridor") {
      fallback = geometry::CorridorScenario::ModelNormalization();
      set = geometry::SafeSet::Corridor();
      r.sources.safe_set = "scenario corridor";
    }
    if (!f->safe_set.empty()) {
      set = geometry::SafeSet::ReadFile(f->safe_set);
      r.sources.safe_set = "--safe-set " + f->safe_set;
    }
    n = fallback;  // the model's metadata and the flags go over it once the model is open
    if (f->center.empty() != f->radius.empty()) ThrowUsageError("plan: --center and --radius go together");
    if (!f->center.empty()) {
      center = ParsePoint2(f->center, "--center");
      const std::vector<double> rv = ParseNumberList(f->radius, "--radius");
      if (rv.size() != 1 || !(rv[0] > 0)) ThrowUsageError("--radius: expected a number > 0");
      radius = rv[0];
      r.sources.center = "--center";
      r.sources.x_prime = "--center and --radius (not certified)";
    }
  }
  if (f->compare_gradient_flow && !center)
    ThrowUsageError("plan: --compare-gradient-flow needs X' (--certificate, or --center and --radius)");
  LoadedMap loaded = LoadMapWithProvenance(model_path);
  r.model_sha256 = loaded.sha256;
  if (cert && model_path != "shear" && r.model_sha256 != cert->model_sha256)  // changed since the check above
    ThrowDataError(model_path + ": changed while it was read");
  r.map = std::move(loaded.map);
  const DiffeoMap* map = r.map.get();
  if (map->dim() != 2)
    ThrowDataError(model_path + ": plan needs a planar map (dim 2), got dim " + std::to_string(map->dim()));
  if (cert || f->compare_gradient_flow) r.enclosure = verify::MapEnclosure::For(*map);
  if (cert) ReproveCertificate(f->certificate, *cert, *map, *r.enclosure, n, *set, &r);
  if (r.sphere_world) {
    try {
      r.sphere_graph = std::make_unique<SphereWorldGraph>(SphereWorldSet{*center, *radius, *r.sphere_world});
    } catch (const Error& e) {
      throw Error(e.code(), f->certificate + ": properties.sphere_world: " + e.what());
    }
  }
  if (f->navigation_exponent != PlanJob::kDefaultNavigationExponent && !(r.sphere_graph && f->closed_loop))
    ThrowUsageError(
        "plan: --navigation-exponent is the sphere-world feedback's; it needs --closed-loop and a "
        "sphere-world certificate");
  if (!(f->navigation_exponent >= 1) || !std::isfinite(f->navigation_exponent))
    ThrowUsageError("plan: --navigation-exponent must be a number >= 1, got " + Num(f->navigation_exponent));
  // Without a certificate: the flags over the model's own normalisation over the scenario's, as certify.
  if (!cert) {
    const ResolvedNormalization resolved =
        ResolveModelNormalization(f->input_scale, f->input_offset, *map, model_path, n,
                                  f->scenario == "corridor" ? "scenario corridor" : "identity (default)");
    n = resolved.normalization;
    r.sources.normalization = resolved.source;
    // A model trained for a disk robot of radius rho (train --robot-radius)
    // plans in its map eroded by rho, as certify and evaluate take it.
    if (set) {
      const ModelHints hints = ReadMapHints(*map, model_path);
      if (hints.robot_radius && *hints.robot_radius > 0) {
        set = geometry::ErodeSafeSet(*set, *hints.robot_radius).set;
        r.sources.safe_set += " eroded by the robot radius " + Num(*hints.robot_radius) + " (model metadata)";
        r.notes.push_back("robot radius " + Num(*hints.robot_radius) +
                          " taken from the model (model metadata robot_radius): the safe set is eroded by it");
        if (f->on_note) f->on_note(r.notes.back());
      }
    }
  }

  // ---- starts and goals -----------------------------------------
  std::string starts_sha, goals_sha;
  NamedPoints& starts = r.starts;
  starts = f->start.empty() ? FilePoints(f->starts) : FlagPoint(f->start, "--start");
  if (!f->starts.empty()) starts_sha = Sha256Hex(ReadFileToString(f->starts));
  NamedPoints& goals = r.goals;
  std::optional<GoalPath>& goal_path = r.goal_path;
  if (moving) {
    goal_path = ReadGoalPath(f->goal_path);
    for (Eigen::Index i = 0; i < goal_path->t.size(); ++i) {
      goals.names.push_back(f->goal_path + ": sample " + std::to_string(i) + " " +
                            PointText(goal_path->x_world.col(i)));
    }
    goals.points = goal_path->x_world;
    const double b = goal_path->SpeedBound();
    if (f->goal_speed_bound > 0 && b > f->goal_speed_bound * (1 + 1e-12))
      ThrowDataError(f->goal_path + ": the path moves at up to " + Num(b) +
                     " world units/s, above --goal-speed-bound " + Num(f->goal_speed_bound));
  } else {
    goals = f->goal.empty() ? FilePoints(f->goals) : FlagPoint(f->goal, "--goal");
    if (!f->goals.empty()) goals_sha = Sha256Hex(ReadFileToString(f->goals));
  }
  const Eigen::Index starts_read = starts.points.cols(), goals_read = goals.points.cols();
  // With a certificate, every start and goal must be proved inside X'.
  if (cert) {
    const verify::MapEnclosure* enclosure = r.enclosure.get();
    auto check = [&](NamedPoints* pts, bool is_path) {
      std::vector<Eigen::Index> keep;
      for (Eigen::Index i = 0; i < pts->points.cols(); ++i) {
        const verify::Membership m = verify::CheckInCertifiedSet(*enclosure, n, *center, *radius, pts->points.col(i));
        if (m.inside() && r.sphere_graph) {
          // X' = g^{-1}(Z): also outside every disk, with the planner's
          // clearance margin (proved, rounding bounded, as the ball's).
          const SphereWorldGraph& graph = *r.sphere_graph;
          std::string why;
          bool proved_inside_disk = false;
          for (int k = 0; k < graph.disks() && why.empty(); ++k) {
            const SphereWorldDisk& d = r.sphere_world->disks[static_cast<size_t>(k)];
            const double rho = graph.inflated_radius(k);
            const verify::Membership md = verify::CheckInCertifiedSet(*enclosure, n, d.center, rho, pts->points.col(i));
            if (md.status == verify::Membership::Status::kOutside) continue;
            proved_inside_disk = md.inside();
            why = pts->names[i] + ": |g(x) - c_" + std::to_string(k) + "| = " + Num(md.distance, 10) +
                  (proved_inside_disk
                       ? " < rho_" + std::to_string(k) + " + margin = " + Num(rho, 10) + ": inside disk " +
                             std::to_string(k) +
                             " of the sphere world (with the planner's clearance margin): outside X' = g^{-1}(Z) of " +
                             f->certificate
                       : " is within the evaluation's rounding [" + Num(md.lower, 17) + ", " + Num(md.upper, 17) +
                             "] of rho_" + std::to_string(k) + " + margin = " + Num(rho, 17) +
                             ": cannot prove it lies outside disk " + std::to_string(k) + " of " + f->certificate);
          }
          if (why.empty()) {
            keep.push_back(i);
            continue;
          }
          if (!f->skip_outside) throw Error(proved_inside_disk ? ExitCode::kViolated : ExitCode::kInconclusive, why);
          r.notes.push_back("skipped " + why);
          if (f->on_note) f->on_note(r.notes.back());
          continue;
        }
        if (m.inside()) {
          keep.push_back(i);
          continue;
        }
        const bool out = m.status == verify::Membership::Status::kOutside;
        const std::string why =
            pts->names[i] + ": |g(x) - c| = " + Num(m.distance, 10) +
            (out ? " >= r = " + Num(*radius, 10) + ": outside the certified set X' of " + f->certificate
                 : " is within the evaluation's rounding [" + Num(m.lower, 17) + ", " + Num(m.upper, 17) +
                       "] of r = " + Num(*radius, 17) + ": cannot prove it lies in X' of " + f->certificate);
        if (!f->skip_outside || is_path) throw Error(out ? ExitCode::kViolated : ExitCode::kInconclusive, why);
        r.notes.push_back("skipped " + why);
        if (f->on_note) f->on_note(r.notes.back());
      }
      NamedPoints kept;
      kept.points.resize(2, static_cast<Eigen::Index>(keep.size()));
      for (size_t k = 0; k < keep.size(); ++k) {
        kept.points.col(static_cast<Eigen::Index>(k)) = pts->points.col(keep[k]);
        kept.names.push_back(pts->names[keep[k]]);
      }
      *pts = kept;
    };
    check(&starts, false);
    check(&goals, moving);
    if (starts.points.cols() == 0 || goals.points.cols() == 0)
      throw Error(ExitCode::kViolated, "plan: no start or no goal left inside X' of " + f->certificate);
  }
  r.request = PlanRequestJson(*f, r, starts_sha, goals_sha, starts_read, goals_read);
  return r;
}

planner::PairProblem ResolvedPlan::Problem(const PlanJob& job) const {
  planner::PairProblem q;
  q.map = map.get();
  q.normalization = normalization;
  q.options = options;
  q.integration = integration;
  q.starts = starts.points;
  q.goals = goals.points;
  q.goal_path = goal_path ? &*goal_path : nullptr;
  q.safe_set = set ? &*set : nullptr;
  q.center = center;
  q.radius = radius;
  q.closed_loop = job.closed_loop;
  q.navigation_exponent = job.navigation_exponent;
  q.compare_gradient_flow = job.compare_gradient_flow;
  q.sphere_world = sphere_graph.get();
  q.speed_limit = job.speed_limit;
  return q;
}

PairResults RunPlan(const PlanJob& job, const ResolvedPlan& r, const std::vector<Eigen::Index>& pair_list) {
  PairResults out = planner::RunPairs(r.Problem(job), pair_list);  // re-timed by --speed-limit there
  // A certified plan's samples are inside the safe set (Thm 1); one outside
  // means the inverse failed.
  if (r.cert)
    for (size_t p = 0; p < pair_list.size(); ++p)
      if (out.outside[p] > 0)
        ThrowInternal("plan: a sample of a certified plan lies outside the safe set (" +
                      r.PairName(static_cast<size_t>(pair_list[p]), job) + "): the inverse failed; please report this");
  return out;
}

PlanOutcome FinishPlan(const PlanJob& flags, const ResolvedPlan& r, const PairResults& all,
                       const PlanOutputs& outputs) {
  PlanOutcome outcome;
  const PlanJob* f = &flags;
  const DiffeoMap* map = r.map.get();
  const Normalization& n = r.normalization;
  const PlanOptions& opt = r.options;
  const bool moving = r.moving;
  const std::optional<reports::PlanningCertificate>& cert = r.cert;
  const std::optional<geometry::SafeSet>& set = r.set;
  const std::optional<Eigen::Vector2d>& center = r.center;
  const std::optional<double>& radius = r.radius;
  const std::optional<MovingGoalTrajectory>& moving_plan = all.moving_plan;
  const std::optional<GoalPath>& goal_path = r.goal_path;
  const std::vector<Trajectory>& trajectories = all.trajectories;
  const PlanStats& stats = all.stats;
  const std::vector<int64_t>& outside = all.outside;
  const std::vector<double>& geodesic = all.geodesic;
  const size_t P = trajectories.size();
  DC_THROW_UNLESS(P == r.pairs());
  int64_t total_outside = 0;
  for (int64_t o : outside) total_outside += o;

  // ---- gradient flow comparison (S9) -------------------------------
  std::optional<verify::GradientFlowResult> gf;
  if (f->compare_gradient_flow) {
    verify::GradientFlowOptions go;
    go.lambda = opt.lambda;
    gf = verify::CompareGradientFlows(*map, n, *center, *radius, go, r.enclosure.get());
  }
  // ---- moving-goal bound (Thm 2) -----------------------------------
  std::optional<verify::MovingGoalBound> bound;
  std::optional<verify::TrackingCheck> tracking;
  if (moving) {
    verify::MovingGoalBound b;
    b.lambda = opt.lambda;
    b.goal_speed_bound = f->goal_speed_bound > 0 ? f->goal_speed_bound : goal_path->SpeedBound();
    if (cert && cert->kappa_upper_bound) {
      b.kappa = verify::WorldKappa(*cert->kappa_upper_bound, n);
      b.kappa_source = "properties.stability.kappa.upper_bound of " + f->certificate;
      b.kappa_certified = true;
    } else if (const double k = verify::StructuralKappa(*map, n); k > 0) {
      b.kappa = k;
      b.kappa_source = "structural nu/mu of the BiLipNet";
      b.kappa_certified = true;
    }
    if (b.kappa > 0) {
      bound = b;
      tracking = verify::CheckTracking(b, *moving_plan, *map, n);
    }
  }

  // ---- safety verdict --------------------------------------------
  std::string safe_by = "unchecked";
  int code = 0;
  if (cert) {
    safe_by = "certificate";
    if (total_outside > 0)
      ThrowInternal("plan: a sample of a certified plan lies outside the safe set (" + r.PairName(0, *f) +
                    "): the inverse failed; please report this");
  } else if (set) {
    safe_by = total_outside == 0 ? "samples" : "violated";
    if (total_outside > 0) {
      for (size_t p = 0; p < P; ++p)
        if (all.first_outside[p] >= 0) {
          const int k = all.first_outside[p];
          outcome.warnings.push_back(
              r.PairName(p, *f) + ": sample " + std::to_string(k) + " at t = " + Num(trajectories[p].t(k)) +
              " s, x = " + PointText(trajectories[p].x_world.col(k)) + " is outside the safe set " + set->source() +
              " (" + std::to_string(total_outside) + " samples outside in all)");
          break;
        }
      code = 1;
    }
  }

  // ---- outputs ---------------------------------------------------
  nlohmann::json out;
  out["schema"] = "diffeocert.plan/1";
  out["safe_by"] = safe_by;
  out["safe_by_statement"] =
      safe_by == "certificate"
          ? "Thm 1: start and goal proved in X' = g^{-1}(B(c, r)), certified inside the safe set; the z-path is a "
            "segment of the ball, so the exact trajectory stays in X'"
      : safe_by == "samples"  ? "every sample lies inside the safe set (sampled, not proved)"
      : safe_by == "violated" ? "some samples lie outside the safe set"
                              : "no certificate and no safe set: nothing was checked";
  if (cert)
    out["certificate"] = {{"path", f->certificate},
                          {"model_sha256", cert->model_sha256},
                          {"center", Vec(cert->center)},
                          {"radius", cert->radius},
                          {"reproved",
                           {{"boundary_lower_bound", r.reproved_lower_bound},
                            {"safe_set_sha256", cert->safe_set_sha256},
                            {"safe_set_reread_from",
                             r.safe_set_reread ? nlohmann::json(cert->safe_set_source) : nlohmann::json(nullptr)}}}};
  if (r.sphere_graph) {
    // Only with a sphere world, so that the no-disk plans stay byte-identical.
    const SphereWorldGraph& g = *r.sphere_graph;
    out["safe_by_statement"] =
        "docs/sphere-worlds.md: start and goal proved in X' = g^{-1}(Z), Z = B(c, R) minus the certificate's "
        "disks, each proved outside every disk with the clearance margin; X' certified inside the safe set; the "
        "z-path is Z's shortest path among the disks inflated by the margin (segments and arcs in the open ball, "
        "at distance >= rho_i + margin from every c_i), so the exact trajectory stays in X'";
    out["z_path"] = "sphere-world shortest path";
    out["certificate"]["reproved"]["boundary_rings"] = "the rings assigned to the exterior";
    out["certificate"]["reproved"]["sphere_world_disks"] = g.disks();
    out["certificate"]["reproved"]["sphere_world_min_disk_gap"] = r.reproved_min_disk_gap;
    nlohmann::json disks = nlohmann::json::array();
    for (int k = 0; k < g.disks(); ++k) {
      const SphereWorldDisk& d = r.sphere_world->disks[static_cast<size_t>(k)];
      disks.push_back({{"center", Vec(d.center)}, {"radius", d.radius}, {"inflated_radius", g.inflated_radius(k)}});
    }
    out["sphere_world"] = {{"planner", "planner/sphere_world_paths.h (visibility graph, Dijkstra per goal)"},
                           {"time_law", PathTimeLawName(TimeLawOf(opt.flow))},
                           {"margin", g.margin()},
                           {"disks", disks},
                           {"z_distance_is", "the z-path's length L, not |z0 - z*|"}};
  }
  out["model"] = r.model_path;
  out["flow"] = FlowName(opt.flow);
  out["lambda"] = opt.lambda;
  out["t_final"] = opt.t_final;
  out["samples"] = opt.samples;
  out["arrival_tolerance"] = opt.arrival_tolerance;
  if (f->speed_limit > 0) {
    nlohmann::json sl = {
        {"speed_limit", f->speed_limit},
        {"field", "f(x) min(1, V / |f(x)|), V = speed_limit (planner/speed_limit.h)"},
        {"proved",
         "the same paths as the flow (a positive scalar factor keeps its orbits), so the same safety; speed at "
         "most V"},
        {"clock",
         "t, arrival_time and velocity_world are the scaled flow's: tau by the quadrature of max(1, |f| / V) over "
         "the samples; t_final is the flow's horizon"}};
    if (cert && cert->speed_per_lambda) {
      const double rate = planner::CertifiedRateWithSpeedLimit(opt.lambda, f->speed_limit, *cert->speed_per_lambda);
      sl["certified_rate"] = rate;
      // An upper bound: ln(100) and the quotient each rounded up.
      sl["time_to_99_percent_at_most"] = std::nextafter(std::nextafter(std::log(100.0), HUGE_VAL) / rate, HUGE_VAL);
      sl["certified_rate_statement"] =
          "|z(tau) - z*| <= |z0 - z*| exp(-rate tau), rate = min(lambda, V / S), S = " + Num(*cert->speed_per_lambda) +
          " the certificate's sup |f| over X' per unit lambda (properties.velocity, not re-proved by plan)";
    }
    out["speed_limit"] = sl;
  }
  out["inverse"] = {{"warm_start", opt.warm_start},
                    {"inverses", stats.inverses},
                    {"cold_fallbacks", stats.cold_fallbacks},
                    {"mean_newton_iterations", stats.mean_newton_iterations()},
                    {"seconds", stats.seconds}};
  nlohmann::json pairs = nlohmann::json::array();
  std::vector<double> ratios, arrivals;
  double max_speed = 0, max_res = 0, max_push = 0, max_dev = 0, cl_final = 0;
  int64_t cl_outside = 0;
  int64_t arrived = 0;
  for (size_t p = 0; p < P; ++p) {
    const Trajectory& tr = trajectories[p];
    const double ratio = geodesic[p] > 0 ? tr.path_length / geodesic[p] : NAN;
    if (std::isfinite(ratio)) ratios.push_back(ratio);
    if (tr.arrival_time) {
      arrivals.push_back(*tr.arrival_time);
      ++arrived;
    }
    max_speed = std::max(max_speed, tr.max_speed);
    max_res = std::max(max_res, tr.max_inverse_residual);
    max_push = std::max(max_push, tr.max_pushforward_residual);
    nlohmann::json j = {{"pair", p},
                        {"start", Vec(tr.start_world)},
                        {"goal", Vec(tr.goal_world)},
                        {"arrival_time", OptionalNumber(tr.arrival_time)},
                        {"path_length", tr.path_length},
                        {"geodesic", FiniteOrNull(geodesic[p])},
                        {"path_to_geodesic", FiniteOrNull(ratio)},
                        {"max_speed", tr.max_speed},
                        {"final_error", tr.final_error},
                        {"z_distance", tr.z_distance},
                        {"max_inverse_residual", tr.max_inverse_residual},
                        {"max_pushforward_residual", tr.max_pushforward_residual}};
    if (set) j["samples_outside_safe_set"] = outside[p];
    if (tr.finite_time_arrival) j["finite_time_arrival"] = *tr.finite_time_arrival;
    if (f->closed_loop && r.sphere_graph) {
      j["closed_loop"] = {{"final_distance", all.cl_final_distance[p]}, {"steps", all.cl_steps[p]}};
      if (set) j["closed_loop"]["samples_outside_safe_set"] = all.cl_outside[p];
      cl_final = std::max(cl_final, all.cl_final_distance[p]);
      if (set) cl_outside += all.cl_outside[p];
    } else if (f->closed_loop) {
      j["closed_loop"] = {{"max_deviation", all.deviation[p]},
                          {"steps", all.cl_steps[p]},
                          {"stop_time", OptionalNumber(all.cl_stop[p])}};
      max_dev = std::max(max_dev, all.deviation[p]);
    }
    if (f->compare_gradient_flow) j["gradient_flow_samples_outside_x_prime"] = all.gradient_leaves[p];
    pairs.push_back(std::move(j));
  }
  nlohmann::json summary = {{"pairs", P},
                            {"arrived", arrived},
                            {"max_speed", max_speed},
                            {"max_inverse_residual", max_res},
                            {"max_pushforward_residual", max_push}};
  if (!ratios.empty())
    summary["path_to_geodesic"] = {{"median", Median(ratios)},
                                   {"min", *std::min_element(ratios.begin(), ratios.end())},
                                   {"max", *std::max_element(ratios.begin(), ratios.end())}};
  if (!arrivals.empty())
    summary["arrival_time"] = {{"median", Median(arrivals)},
                               {"max", *std::max_element(arrivals.begin(), arrivals.end())}};
  if (set) summary["samples_outside_safe_set"] = total_outside;
  if (!all.geodesic_skipped.empty()) {
    summary["geodesic_skipped"] = all.geodesic_skipped;
    outcome.warnings.push_back("plan: no path/geodesic ratios: " + all.geodesic_skipped);
  }
  if (f->closed_loop && r.sphere_graph) {
    summary["closed_loop_max_final_distance"] = cl_final;
    if (set) summary["closed_loop_samples_outside_safe_set"] = cl_outside;
    out["closed_loop"] = {
        {"field",
         "navigation function of Rimon and Koditschek (1992) on Z, pulled back as the natural gradient "
         "(planner/sphere_world_feedback.h)"},
        {"exponent", f->navigation_exponent},
        {"lambda", opt.lambda},
        {"proved",
         "forward invariance of Z: phi = 1 on the boundary of Z and < 1 inside, and -grad phi has a non-positive "
         "outward component there, so the exact flow never leaves Z, nor its preimage X'"},
        {"not_proved",
         "convergence: almost every start converges when the exponent is at least a bound that depends on the "
         "world; these pairs' final distances are what was measured, not a certificate"}};
  } else if (f->closed_loop) {
    summary["closed_loop_max_deviation"] = max_dev;
  }
  out["summary"] = summary;
  out["pairs"] = pairs;
  if (P == 1) {
    const Trajectory& tr = trajectories[0];
    out["t"] = std::vector<double>(tr.t.data(), tr.t.data() + tr.t.size());
    out["x_world"] = PointsToJson(tr.x_world);
    out["z"] = PointsToJson(tr.z);
    out["velocity_world"] = PointsToJson(tr.velocity_world);
    out["max_inverse_residual"] = tr.max_inverse_residual;
    out["max_pushforward_residual"] = tr.max_pushforward_residual;
    if (set) out["samples_outside_safe_set"] = outside[0];
    if (f->closed_loop && r.sphere_graph) out["closed_loop_x_world"] = PointsToJson(all.cl_path);
  }
  if (moving) {
    nlohmann::json mg = {{"goal_path", f->goal_path},
                         {"goal_speed_bound", bound ? bound->goal_speed_bound : goal_path->SpeedBound()},
                         {"goal_world", PointsToJson(moving_plan->goal_world)},
                         {"tracking_error",
                          std::vector<double>(moving_plan->tracking_error.data(),
                                              moving_plan->tracking_error.data() + moving_plan->tracking_error.size())},
                         {"integration_steps", moving_plan->integration_steps}};
    if (bound) {
      mg["status"] = bound->kappa_certified ? "certified" : "measured";
      mg["statement"] = bound->Statement();
      mg["kappa"] = bound->kappa;
      mg["kappa_source"] = bound->kappa_source;
      mg["tracking_floor"] = bound->Floor();
      mg["sampled"] = {{"max_error", tracking->max_error},
                       {"max_ratio_to_bound", tracking->max_ratio},
                       {"at_time", tracking->at_time},
                       {"final_error", tracking->final_error},
                       {"z_max_ratio", tracking->z_max_ratio}};
      if (!tracking->holds()) code = std::max(code, 1);
    } else {
      mg["status"] = "skipped";
      mg["statement"] = "no kappa: the map has no structural bounds and no certificate gives one";
    }
    out["moving_goal"] = mg;
  }
  if (gf) {
    nlohmann::json g = {{"natural_gradient",
                         {{"status", "certified"},
                          {"statement", verify::NaturalGradientStatement()},
                          {"max_outward_sampled", gf->natural_max_outward_sampled}}},
                        {"gradient", {{"max_outward", gf->gradient_max_outward}, {"found_by", gf->found_by}}},
                        {"seconds", gf->seconds}};
    if (gf->gradient_witness) {
      const auto& w = *gf->gradient_witness;
      g["gradient"]["status"] = "violated";
      g["gradient"]["witness"] = {{"boundary_world", Vec(w.boundary_world)},
                                  {"goal_world", Vec(w.goal_world)},
                                  {"outward", w.outward},
                                  {"angle", w.angle},
                                  {"goal_in_x_prime", w.goal_in_x_prime}};
    } else {
      g["gradient"]["status"] = "inconclusive";
    }
    out["gradient_flow"] = g;
  }
  if (outputs.csv) {
    std::string csv = "pair,t,x,y\n";
    for (size_t p = 0; p < P; ++p) {
      const Trajectory& tr = trajectories[p];
      for (Eigen::Index k = 0; k < tr.t.size(); ++k) {
        csv += std::to_string(p);
        csv += ',';
        AppendNumber(&csv, tr.t(k));
        csv += ',';
        AppendNumber(&csv, tr.x_world(0, k));
        csv += ',';
        AppendNumber(&csv, tr.x_world(1, k));
        csv += '\n';
      }
    }
    outcome.csv = std::move(csv);
  }
  if (outputs.svg) {
    Figure fig;
    fig.safe_set = set;
    fig.total_pairs = P;
    if (cert && !cert->x_prime_boundary_world.empty()) {
      fig.x_prime = cert->x_prime_boundary_world;
    } else if (center) {
      verify::CoverageOptions co;
      co.max_points = 20000;
      if (set) {
        fig.x_prime = verify::MeasureCoverage(*map, *set, n, *center, *radius, co).boundary_world;
      } else {
        PointBatch zc(2, 721);
        for (int i = 0; i <= 720; ++i)
          zc.col(i) = *center + *radius * Eigen::Vector2d(std::cos(2 * M_PI * i / 720), std::sin(2 * M_PI * i / 720));
        const Eigen::Matrix2Xd xw = n.ToWorld(map->Inverse(zc));
        for (Eigen::Index i = 0; i < xw.cols(); ++i) fig.x_prime.push_back(xw.col(i));
      }
    }
    const size_t shown = std::min<size_t>(P, static_cast<size_t>(f->svg_max_trajectories));
    for (size_t i = 0; i < shown; ++i) {
      const size_t p = shown == P ? i : i * P / shown;
      fig.trajectories.push_back(&trajectories[p]);
      if (f->compare_gradient_flow) fig.gradient_paths.push_back(all.gradient_paths[p]);
    }
    if (moving)
      for (Eigen::Index k = 0; k < moving_plan->goal_world.cols(); ++k)
        fig.goal_path.push_back(moving_plan->goal_world.col(k));
    if (gf) {
      fig.witness = gf->gradient_witness;
      // Both fields on the boundary of X' for the first goal (Fig. 5 of the paper).
      const Eigen::Vector2d goal_model = n.ToModel(Eigen::VectorXd(trajectories[0].goal_world));
      const Eigen::Vector2d zg = map->Evaluate(Eigen::VectorXd(goal_model));
      PointBatch zc(2, 48);
      for (int i = 0; i < 48; ++i)
        zc.col(i) = *center + *radius * Eigen::Vector2d(std::cos(2 * M_PI * i / 48), std::sin(2 * M_PI * i / 48));
      const PointBatch xb = map->Inverse(zc);
      const Eigen::Matrix2Xd fn = FlowField(*map, n, Flow::kNaturalGradient, xb, zg, opt.lambda);
      const Eigen::Matrix2Xd fg = FlowField(*map, n, Flow::kGradient, xb, zg, opt.lambda);
      const Eigen::Matrix2Xd xw = n.ToWorld(xb);
      for (int i = 0; i < 48; ++i) {
        fig.natural_arrows.push_back({xw.col(i), fn.col(i).cwiseQuotient(n.scale)});
        fig.gradient_arrows.push_back({xw.col(i), fg.col(i).cwiseQuotient(n.scale)});
      }
    }
    std::ostringstream title;
    title << (moving ? "moving goal" : std::to_string(P) + (P == 1 ? " trajectory" : " trajectories"));
    if (shown < P) title << " (" << shown << " drawn)";
    title << ", " << FlowName(opt.flow) << " flow, lambda = " << Num(opt.lambda) << ", safe by " << safe_by;
    fig.title = title.str();
    outcome.svg = RenderFigure(fig);
  }
  if (f->reproducible) reports::RemoveTimings(&out);
  // The brief report: what was planned, how many arrived, what makes it safe.
  std::ostringstream summary_text;
  summary_text << P << (P == 1 ? " pair" : " pairs") << ", " << arrived << " arrived";
  if (!arrivals.empty()) summary_text << " (median " << Num(Median(arrivals), 4) << " s)";
  if (f->speed_limit > 0) summary_text << " at most " << Num(f->speed_limit, 4) << " world units/s";
  summary_text << ", safe by " << safe_by;
  if (set) summary_text << " (" << total_outside << " samples outside the safe set)";
  outcome.summary = summary_text.str();
  outcome.plan = std::move(out);
  outcome.exit_code = code;
  return outcome;
}

PlanOutcome RunPlanJob(const PlanJob& job, const PlanOutputs& outputs) {
  const ResolvedPlan r = ResolvePlan(job);
  std::vector<Eigen::Index> all(r.pairs());
  for (size_t p = 0; p < all.size(); ++p) all[p] = static_cast<Eigen::Index>(p);
  return FinishPlan(job, r, RunPlan(job, r, all), outputs);
}

void ApplyPlanDefaults(PlanJob* job, bool lambda_given, bool t_final_given) {
  auto note = [&](const std::string& line) {
    if (job->on_note) job->on_note(line);
  };
  if (!job->certificate.empty()) {
    // The certificate's speed statements hold at its lambda: plan there unless told otherwise.
    const std::optional<double> certified = reports::ReadPlanningCertificate(job->certificate).lambda;
    // With --speed-limit the limit bounds the speed, not a small lambda: the
    // paper's lambda = 1 then gives the same paths, at most V, and faster.
    if (certified && !lambda_given && job->speed_limit > 0) {
      job->options.lambda = 1;
      if (*certified != 1)
        note("lambda = 1 (--speed-limit bounds the speed; the certificate's lambda " + FormatDouble(*certified) +
             " would bound it without one, and slow every path)");
    } else {
      if (certified && !lambda_given) job->options.lambda = *certified;
      // Said when it matters: the default 1 would differ, or the given lambda departs from the certificate.
      if (certified && (lambda_given ? *certified != job->options.lambda : *certified != 1))
        note("lambda = " + FormatDouble(job->options.lambda) +
             (!lambda_given ? " (the certificate's)"
                            : " (--lambda; the certificate's is " + FormatDouble(*certified) + ")"));
    }
  }
  // The z-line decays as e^{-lambda t}: a robot's small certified lambda needs a longer
  // horizon to arrive (at lambda 1 this is the default 10 s).
  if (!t_final_given && job->options.lambda > 0 && job->options.lambda != 1) {
    job->options.t_final = 10.0 / job->options.lambda;
    note("t-final = " + FormatDouble(job->options.t_final) + " s (10 / lambda)");
  }
}

}  // namespace diffeocert::api
