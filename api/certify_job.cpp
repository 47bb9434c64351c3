#include <diffeocert/api/certify_job.h>

#include <tbb/global_control.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <iomanip>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>

#include <diffeocert/api/model_normalization.h>
#include <diffeocert/geometry/erosion.h>
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/reports/certificate_json.h>
#include <diffeocert/reports/coverage_advice.h>
#include <diffeocert/reports/figure_data.h>
#include <diffeocert/reports/typical_path.h>
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/directed_decimal.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/labelled_data.h>
#include <diffeocert/src/load_map.h>
#include <diffeocert/src/model_metadata.h>
#include <diffeocert/src/parse_number.h>
#include <diffeocert/src/safetensors.h>
#include <diffeocert/src/sha256.h>
#include <diffeocert/verify/certificate.h>
#include <diffeocert/verify/methods.h>
#include <diffeocert/verify/rounding.h>

namespace diffeocert::api {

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

nlohmann::json Vec(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

geometry::SafeSet LoadSafeSet(const SafeSetSource& s, const std::string& property_path) {
  const std::string where = property_path.empty() ? "safe set" : property_path + ": safe_set";
  switch (s.kind) {
    case SafeSetSource::Kind::kFile:
      return geometry::SafeSet::ReadFile(s.text);
    case SafeSetSource::Kind::kWkt:
      return geometry::SafeSet::ParseWkt(s.text, where);
    case SafeSetSource::Kind::kGeoJson:
      return geometry::SafeSet::ParseGeoJson(s.text, where);
    case SafeSetSource::Kind::kScenario:
      if (s.text != "corridor") ThrowUsageError("unknown scenario \"" + s.text + "\" (known: corridor)");
      return geometry::SafeSet::Corridor();
  }
  ThrowInternal("unknown safe set kind");
}

nlohmann::json SkippedProperty(const std::string& statement, const std::string& why) {
  return {{"status", "skipped"}, {"statement", statement}, {"detail", why}};
}

const nlohmann::json* At(const nlohmann::json& j, std::initializer_list<const char*> path) {
  const nlohmann::json* at = &j;
  for (const char* k : path) {
    if (!at->is_object()) return nullptr;
    auto it = at->find(k);
    if (it == at->end() || it->is_null()) return nullptr;
    at = &*it;
  }
  return at;
}

std::optional<double> NumberAt(const nlohmann::json& j, std::initializer_list<const char*> path) {
  const nlohmann::json* v = At(j, path);
  if (!v || !v->is_number()) return std::nullopt;
  return v->get<double>();
}

std::string Short(double v, int digits = 6) {
  std::ostringstream o;
  o << std::setprecision(digits) << v;
  return o.str();
}

// 0.981584 -> "98.16%" (two decimals: enough to read, the exact share is in "value"),
// rounded the safe way for a proved bound: a lower bound down, an upper bound up.
std::string Percent(double share, Rounding rounding = Rounding::kNearest) {
  return FormatRoundedFixed(share, rounding, 2, 2) + "%";
}

}  // namespace

nlohmann::json ArchitectureJson(const DiffeoMap& map) {
  nlohmann::json j;
  j["kind"] = map.kind();
  j["dim"] = map.dim();
  if (const auto* net = dynamic_cast<const BiLipNet*>(&map)) {
    j["depth"] = net->depth();
    j["units"] = net->params().units;
    j["variant"] = VariantName(net->params().variant);
    j["parameters"] = net->params().ParameterCount();
    if (net->params().variant == BiLipVariant::kLogNuTau) j["tau"] = net->params().tau;
  } else {
    j["depth"] = 0;
    j["units"] = nlohmann::json::array();
    j["variant"] = "analytic";
    j["parameters"] = 0;
  }
  if (auto b = map.structural_bounds()) {
    j["structural_mu"] = b->mu;
    j["structural_nu"] = b->nu;
  } else {
    j["structural_mu"] = nullptr;
    j["structural_nu"] = nullptr;
  }
  return j;
}

void ApplyGates(const Gates& gates, nlohmann::json* cert) {
  nlohmann::json& c = *cert;
  if (!gates.any()) return;
  const std::string before = c.value("verdict", "inconclusive");  // other gates included
  const std::string safety = c.value("safety_verdict", before);   // the proof's own
  nlohmann::json& props = c["properties"];
  auto missing = [&](const std::string& what) {
    // Not measured because the safety proof did not hold, or this run did not compute it.
    if (safety == "certified")
      return std::pair<std::string, std::string>{"inconclusive", what + " is not in this certificate"};
    return std::pair<std::string, std::string>{
        "skipped", what + " is computed only on a certified X' (the safety verdict is " + safety + ")"};
  };
  std::vector<std::string> failed, open;
  auto record = [&](const std::string& name, nlohmann::json g) {
    const std::string status = g["status"];
    g["passed"] = status == "certified" || status == "measured" ? nlohmann::json(true)
                  : status == "violated"                        ? nlohmann::json(false)
                                                                : nlohmann::json(nullptr);
    if (status == "violated") failed.push_back(name + " (" + g.value("detail", "") + ")");
    if (status == "inconclusive") open.push_back(name + " (" + g.value("detail", "") + ")");
    props["gate_" + name] = g;
  };

  if (gates.min_coverage) {
    const double m = *gates.min_coverage;
    const auto* cov = At(props, {"coverage"});
    const auto v = cov && cov->value("status", "") != "skipped" ? NumberAt(*cov, {"value"}) : std::nullopt;
    // Proved bounds decide when they can; the measurement only without them.
    const auto lo = cov ? NumberAt(*cov, {"proved", "lower"}) : std::nullopt;
    const auto hi = cov ? NumberAt(*cov, {"proved", "upper"}) : std::nullopt;
    const std::string how = !v ? "" : lo && hi ? " (proved over the linear regions of g)" : " (measured, not proved)";
    nlohmann::json g = {
        {"statement", "coverage area(X') / area(X_safe) >= " + Short(m) + how}, {"limit", m}, {"method", "gate"}};
    if (!v) {
      const auto [status, why] = missing("the coverage");
      g["status"] = status;
      g["detail"] = why;
    } else if (lo && hi) {
      g["value"] = *v;
      g["proved_lower"] = *lo;
      g["proved_upper"] = *hi;
      if (*lo >= m) {
        g["status"] = "certified";
        g["detail"] = "proved coverage >= " + Percent(*lo, Rounding::kDown) + " >= required " + Percent(m);
      } else if (*hi < m) {
        g["status"] = "violated";
        g["detail"] = "proved coverage <= " + Percent(*hi, Rounding::kUp) + " < required " + Percent(m);
      } else {
        // The bracket is ~1e-9 wide: the measurement (a polygon) is no closer to the truth.
        g["status"] = "inconclusive";
        g["detail"] = "coverage is proved only within [" + FormatRounded(*lo, Rounding::kDown, 12) + ", " +
                      FormatRounded(*hi, Rounding::kUp, 12) + "], which contains the required " + Short(m);
      }
    } else {
      g["value"] = *v;
      g["status"] = *v >= m ? "measured" : "violated";
      g["detail"] = "measured coverage " + Percent(*v) + (*v >= m ? " >= " : " < ") + "required " + Percent(m);
    }
    record("min_coverage", g);
  }
  std::string verdict = before;
  std::string why = c.value("explanation", "");
  if (!failed.empty()) {
    verdict = "violated";
    for (const auto& f : failed) why += "; gate " + f;
  } else if (!open.empty() && before == "certified") {
    verdict = "inconclusive";
    for (const auto& o : open) why += "; gate " + o;
  }
  if (verdict != before) {
    if (!c.contains("safety_verdict")) c["safety_verdict"] = safety;
    c["verdict"] = verdict;
    c["explanation"] = why;
  }
}

nlohmann::json ModelDefaultsJson(const DiffeoMap& map, const std::string& source) {
  const ModelHints h = ReadMapHints(map, source);
  nlohmann::json j;
  j["normalization"] = nullptr;
  if (h.normalization)
    j["normalization"] = {{"scale", Vec(h.normalization->scale)}, {"offset", Vec(h.normalization->offset)}};
  j["goal_world"] = nullptr;
  if (h.goal_world) j["goal_world"] = nlohmann::json::array({h.goal_world->x(), h.goal_world->y()});
  j["training_box"] = h.box_lo && h.box_hi ? nlohmann::json{{"lo", {h.box_lo->x(), h.box_lo->y()}},
                                                            {"hi", {h.box_hi->x(), h.box_hi->y()}}}
                                           : nlohmann::json(nullptr);
  j["safe_set"] = h.safe_set.empty() ? nlohmann::json(nullptr) : nlohmann::json(h.safe_set);
  j["robot_radius"] = h.robot_radius ? nlohmann::json(*h.robot_radius) : nlohmann::json(nullptr);
  // The disks the map was trained onto (certify proves them by default).
  j["sphere_world"] = nullptr;
  if (h.sphere_world && !h.sphere_world->empty()) {
    nlohmann::json disks = nlohmann::json::array();
    for (const auto& d : h.sphere_world->disks)
      disks.push_back({{"center", {d.center.x(), d.center.y()}},
                       {"radius", d.radius},
                       {"hole_world", {d.hole_world.x(), d.hole_world.y()}}});
    j["sphere_world"] = {{"disks", disks}};
  }
  return j;
}

CertifyOutcome RunCertify(const CertifyJob& job) {
  const LoadedMap loaded = LoadMapWithProvenance(job.model);
  return RunCertify(job, *loaded.map, loaded.sha256);
}

std::unique_ptr<PreparedCertify> PrepareCertify(const CertifyJob& job, const DiffeoMap& map,
                                                const std::string& model_sha256) {
  const PropertySpec& p = job.property;
  if (!p.safe_set)
    ThrowUsageError("certify needs a safe set (--safe-set FILE, --scenario corridor or a property file)");
  const bool corridor = p.safe_set->kind == SafeSetSource::Kind::kScenario;
  // Defaults, most specific first: the property (flags, file), the model's own
  // metadata, the scenario, identity. Every override is stated in the notes.
  const ModelHints hints = ReadMapHints(map, job.model);
  std::vector<std::string> notes, warnings;

  // The robot's footprint: the given one, else the one the model was trained
  // for (train --robot-radius), named as a default taken from the model.
  std::optional<double> robot_radius = p.robot_radius;
  std::string robot_radius_source;
  if (p.robot_radius) {
    robot_radius_source =
        job.property_path.empty() ? "--robot-radius" : "--robot-radius or robot_radius of " + job.property_path;
    if (hints.robot_radius && *hints.robot_radius != *p.robot_radius)
      warnings.push_back("the robot radius " + FormatDouble(*p.robot_radius) + " (" + robot_radius_source +
                         ") differs from the " + FormatDouble(*hints.robot_radius) +
                         " the model was trained for (model metadata robot_radius): its data lie in the map eroded "
                         "by " +
                         FormatDouble(*hints.robot_radius) +
                         "; drop --robot-radius to certify for that robot, "
                         "or retrain with --robot-radius " +
                         FormatDouble(*p.robot_radius));
  } else if (hints.robot_radius && *hints.robot_radius > 0) {
    robot_radius = hints.robot_radius;
    robot_radius_source = "model metadata robot_radius";
    notes.push_back("robot radius " + FormatDouble(*robot_radius) +
                    " taken from the model (model metadata robot_radius, the footprint it was trained for): the safe "
                    "set is eroded by it; --robot-radius overrides");
  }
  std::optional<geometry::Erosion> erosion;
  std::optional<double> area_before;
  geometry::SafeSet loaded = LoadSafeSet(*p.safe_set, job.property_path);
  if (robot_radius && *robot_radius > 0) {
    area_before = loaded.Area();
    erosion = geometry::ErodeSafeSet(loaded, *robot_radius);
    loaded = erosion->set;
  }
  auto prepared = std::make_unique<PreparedCertify>(std::move(loaded));
  prepared->corridor = corridor;
  const geometry::SafeSet& safe_set = prepared->safe_set;
  if (map.dim() != 2) ThrowUsageError("certify needs a planar map (dim 2), model has dim " + std::to_string(map.dim()));
  std::string normalization_source = "identity (default)";
  Normalization normalization = Normalization::Identity(2);
  if (hints.normalization) {
    normalization = *hints.normalization;
    normalization_source = "model metadata";
    if (corridor && !Same(normalization, geometry::CorridorScenario::ModelNormalization()))
      notes.push_back("the model's normalisation (" + Describe(normalization) +
                      ") is used instead of the corridor scenario's");
  } else if (corridor) {
    normalization = geometry::CorridorScenario::ModelNormalization();
    normalization_source = "scenario corridor";
  }
  if (p.input_scale || p.input_offset) {
    const Normalization before = normalization;
    const Normalization given = Normalization::FromLists(p.input_scale.value_or(std::vector<double>{}),
                                                         p.input_offset.value_or(std::vector<double>{}), 2);
    if (p.input_scale) normalization.scale = given.scale;
    if (p.input_offset) normalization.offset = given.offset;
    if (normalization_source != "identity (default)" && !Same(before, normalization))
      notes.push_back("--input-scale/--input-offset override the " + normalization_source + " normalisation (" +
                      Describe(before) + "); using " + Describe(normalization));
    normalization_source = job.property_path.empty() ? "flags" : "property (" + job.property_path + ") or flags";
  }

  verify::CertifyRequest& q = prepared->request;
  q.map = &map;
  q.safe_set = &safe_set;
  q.normalization = normalization;
  std::string center_source;  // options.center_source
  std::string& default_center_source = prepared->default_center_source;
  if (p.center) {
    q.center = *p.center;
    center_source = job.center_given_by.empty() ? "--center" : job.center_given_by;
  } else if (p.center_point) {
    q.center_point_world = *p.center_point;
    center_source = job.center_given_by.empty() ? "--center-point" : job.center_given_by;
    if (hints.goal_world && *hints.goal_world != *p.center_point)
      notes.push_back("the given centre point overrides the model's training goal (" +
                      FormatDouble(hints.goal_world->x()) + ", " + FormatDouble(hints.goal_world->y()) + ")");
  } else if (hints.goal_world) {
    q.center_point_world = *hints.goal_world;
    center_source = "model metadata (training goal)";
    default_center_source = "model metadata goal_world";
  } else if (corridor) {
    q.center_point_world = geometry::CorridorScenario::TrainingGoal();
    center_source = "scenario corridor (training goal)";
    default_center_source = "scenario:corridor training goal";
  } else {
    ThrowUsageError(
        "certify needs a centre: --center-point X,Y or --center Z1,Z2 (or center_point in the property "
        "file); the model records no training goal");
  }
  // A default taken from the model that does not fit this map is named.
  if (!default_center_source.empty() && safe_set.Locate(*q.center_point_world) != geometry::Location::kInside) {
    const geometry::Box b = safe_set.BoundingBox();
    warnings.push_back("the centre point (" + FormatDouble(q.center_point_world->x()) + ", " +
                       FormatDouble(q.center_point_world->y()) + ") comes from the " + center_source +
                       " and is not inside this safe set (x in [" + FormatDouble(b.lo.x()) + ", " +
                       FormatDouble(b.hi.x()) + "], y in [" + FormatDouble(b.lo.y()) + ", " + FormatDouble(b.hi.y()) +
                       "]): pass --center-point X,Y inside it, or retrain with this map's goal "
                       "(train --safe-set MAP --goal X,Y)");
  }
  if (hints.box_lo && hints.box_hi) {
    const geometry::Box b = safe_set.BoundingBox();
    if ((b.lo.array() < hints.box_lo->array()).any() || (b.hi.array() > hints.box_hi->array()).any())
      warnings.push_back("the safe set's bounding box [" + FormatDouble(b.lo.x()) + ", " + FormatDouble(b.hi.x()) +
                         "] x [" + FormatDouble(b.lo.y()) + ", " + FormatDouble(b.hi.y()) +
                         "] extends beyond the box the model was trained on [" + FormatDouble(hints.box_lo->x()) +
                         ", " + FormatDouble(hints.box_hi->x()) + "] x [" + FormatDouble(hints.box_lo->y()) + ", " +
                         FormatDouble(hints.box_hi->y()) +
                         "] (model metadata), which its normalisation and data were fitted to: retrain on this map "
                         "(train --safe-set MAP --goal X,Y)");
  }
  if (p.radius) q.radius = *p.radius;
  // The sphere world, most specific first: --sphere-world, the property
  // file, the model's metadata (the disks it was trained onto); "none" turns it off.
  if (p.sphere_world && p.sphere_world->kind != SphereWorldSpec::Kind::kNone) {
    verify::SphereWorldRequest s;
    s.auto_disks = p.sphere_world->kind == SphereWorldSpec::Kind::kAuto;
    s.world = p.sphere_world->world;
    s.source = p.sphere_world->source;
    q.sphere_world = s;
  } else if (!p.sphere_world && hints.sphere_world && !hints.sphere_world->empty()) {
    verify::SphereWorldRequest s;
    s.world = *hints.sphere_world;
    s.source = job.model + " (model metadata sphere_world)";
    q.sphere_world = s;
  }
  if (q.sphere_world) {
    q.sphere_world->minimal_radii = !q.radius.has_value();
    notes.push_back("sphere world from " + q.sphere_world->source +
                    (q.sphere_world->auto_disks
                         ? " (a disk per hole)"
                         : " (" + std::to_string(q.sphere_world->world.disks.size()) + " disk(s))"));
  }
  const std::string method = p.method.value_or("auto");
  const std::optional<verify::ClearanceMethod> clearance_method = verify::ClearanceMethodFromFlag(method);
  if (!clearance_method) ThrowUsageError("unknown method \"" + method + "\"");
  q.clearance.method = *clearance_method;
  if (p.tolerance) {
    if (!(*p.tolerance > 0 && *p.tolerance < 1)) ThrowUsageError("tolerance must be in (0, 1)");
    q.clearance.branch_and_bound.tolerance = *p.tolerance;
  }
  q.clearance.run_search = job.run_search;
  if (job.full_search && !job.run_search) ThrowUsageError("--full-search and --no-search exclude each other");
  q.clearance.full_search = job.full_search;
  q.measure_coverage = job.measure_coverage;
  q.coverage.polygon_when_proved = job.figures;  // only the figures need the polygon beside a proof
  q.certify_local_constants = job.measure_local_bounds;
  const double lambda = p.lambda.value_or(1.0);
  if (!(lambda > 0 && std::isfinite(lambda))) ThrowUsageError("lambda must be a finite number > 0");
  q.local_constants.lambda = lambda;
  prepared->lambda = lambda;
  // The gates on proved constants join the verdict in verify/; min_coverage (a
  // measurement) is applied to the certificate below.
  q.gates.max_velocity_world = p.gates.max_velocity;
  q.gates.max_kappa = p.gates.max_kappa;
  q.gates.min_sigma = p.gates.min_sigma;
  q.compare_gradient_flows = job.compare_gradient_flows;
  if (!job.full_search) {
    // A falsification of a flow the planner does not use: the batched samples
    // find a witness (within 0.04% of the refined sup on the shipped model) at
    // a tenth of the cost of DIRECT-L + Ipopt, which --full-search adds.
    q.gradient_flow.global_evaluations = 0;
    q.gradient_flow.starts = 0;
  }
  if (p.goal_speed_bound) {
    verify::MovingGoalOptions mg;
    mg.goal_speed_bound = *p.goal_speed_bound;
    mg.lambda = lambda;
    q.moving_goal = mg;
  }
  if (q.gates.any() && !job.measure_local_bounds)
    ThrowUsageError("the max_velocity, max_kappa and min_sigma gates need the local constants: drop --no-local-bounds");
  q.progress = job.progress;
  // The engines' options, checked once here (each engine would refuse them too, later).
  ThrowUnlessValid(q.clearance);
  ThrowUnlessValid(q.local_constants);
  ThrowUnlessValid(q.gradient_flow);
  if (q.moving_goal) ThrowUnlessValid(*q.moving_goal);
  std::optional<LabelledData>& data = prepared->data;
  if (p.data) {
    data = ReadLabelledData(*p.data);
    q.data = &*data;
  }
  for (const std::string& n : notes)
    if (job.on_note) job.on_note("note: " + n);
  for (const std::string& w : warnings)
    if (job.on_note) job.on_note("warning: " + w);
  reports::InputDescription& in = prepared->inputs;
  in.model_path = job.model;
  in.model_sha256 = model_sha256;
  in.architecture = ArchitectureJson(map);
  in.safe_set_source = p.safe_set->Describe(job.property_path);
  in.safe_set_wkt = safe_set.ToWkt();
  in.safe_set_sha256 = Sha256Hex(in.safe_set_wkt);
  in.safe_set_area = safe_set.Area();
  in.normalization = {
      {"scale", Vec(normalization.scale)}, {"offset", Vec(normalization.offset)}, {"source", normalization_source}};
  auto optional_number = [](const std::optional<double>& v) {
    return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
  };
  in.options = {{"method_requested", method},
                {"radius_requested", p.radius ? nlohmann::json(*p.radius) : nlohmann::json("max")},
                {"tolerance", q.clearance.branch_and_bound.tolerance},
                {"search", job.run_search},
                {"full_search", job.full_search},
                {"coverage", job.measure_coverage},
                {"local_constants", job.measure_local_bounds},
                {"lambda", lambda},
                {"max_velocity", optional_number(p.gates.max_velocity)},
                {"max_kappa", optional_number(p.gates.max_kappa)},
                {"min_sigma", optional_number(p.gates.min_sigma)},
                {"center_source", center_source},
                {"notes", notes}};
  if (data)
    in.data_file = {{"path", *p.data},
                    {"sha256", data->sha256},
                    {"points", data->size()},
                    {"label_convention", "0 = safe, 1 = unsafe (.mat: 0 = safe, 1-4 = boundary samples)"}};
  in.created_utc = job.reproducible ? "" : UtcNow();
  in.warnings = warnings;
  if (erosion)
    prepared->robot = {
        {"footprint", "disk"},
        {"radius", erosion->radius},
        {"radius_source", robot_radius_source},
        {"area_before_erosion", *area_before},
        {"eroded_area", in.safe_set_area},
        {"method", "safe set minus the exact Minkowski sum of its complement with a regular " +
                       std::to_string(erosion->sides) +
                       "-gon containing the disk of radius rho + margin (CGAL Epeck), vertices rounded to "
                       "double within the margin: the polygon lies inside the exact erosion"},
        {"margin", erosion->margin}};
  return prepared;
}

namespace {

// The certified world speed bound sup |f| of a certificate, when proved.
std::optional<double> CertifiedSpeed(const verify::Certificate& c) {
  if (!c.local_constants || !c.local_constants->proved) return std::nullopt;
  const double v = c.local_constants->velocity.upper_bound_world;
  if (!(v > 0 && std::isfinite(v))) return std::nullopt;
  return v;
}

// --max-speed V: sup |f| is linear in lambda (f = lambda G^{-1} (z* - z)), so
// lambda* = V / U(1) with U(lambda) the certified bound at lambda. U is computed
// with rounding (upward), so lambda* starts a few ulps below V / U(1) and the
// certificate at lambda* is re-run and checked: U(lambda*) <= V, else lower.
CertifyOutcome RunCertifyForSpeed(const CertifyJob& job, const DiffeoMap& map, const std::string& model_sha256) {
  const double v_max = *job.property.max_speed;
  if (!(v_max > 0 && std::isfinite(v_max))) ThrowUsageError("--max-speed must be a finite number > 0");
  if (job.property.lambda) ThrowUsageError("--max-speed and --lambda exclude each other: --max-speed chooses lambda");
  if (!job.measure_local_bounds) ThrowUsageError("--max-speed needs the local constants: drop --no-local-bounds");
  CertifyJob probe = job;
  probe.property.max_speed.reset();
  probe.property.lambda = 1.0;
  probe.property.gates = {};  // the gates are judged at lambda*, not at the probe's rate
  probe.figures = false;
  probe.measure_coverage = false;
  probe.compare_gradient_flows = false;
  probe.on_note = nullptr;  // the final run states them
  const std::unique_ptr<PreparedCertify> first = PrepareCertify(probe, map, model_sha256);
  const verify::Certificate at_one = verify::Certify(first->request);
  const std::optional<double> u1 = CertifiedSpeed(at_one);

  nlohmann::json record = {{"statement",
                            "lambda = the largest rate whose certified sup |f| over X' is <= max_speed "
                            "(sup |f| is linear in lambda; rounding included)"},
                           {"max_speed", v_max}};
  CertifyJob final_job = job;
  final_job.property.max_speed.reset();
  double lambda = 1;
  std::optional<CertifyOutcome> out;
  std::optional<double> speed;
  if (u1) {
    record["speed_at_lambda_1"] = *u1;
    lambda = verify::RoundDown(v_max / *u1, 4);
    for (int attempt = 0; attempt < 4 && lambda > 0; ++attempt) {
      final_job.property.lambda = lambda;
      const std::unique_ptr<PreparedCertify> p = PrepareCertify(final_job, map, model_sha256);
      const verify::Certificate c = verify::Certify(p->request);
      speed = CertifiedSpeed(c);
      out = FinishCertify(final_job, *p, map, c);
      if (!speed || *speed <= v_max) break;
      lambda = verify::RoundDown(lambda * (v_max / *speed), 4);  // below by the overshoot, and a few ulps
      out.reset();
    }
  }
  if (!out) {  // no certified speed to scale: the run at lambda = 1, stated as such
    final_job.property.lambda = 1.0;
    const std::unique_ptr<PreparedCertify> p = PrepareCertify(final_job, map, model_sha256);
    const verify::Certificate c = verify::Certify(p->request);
    out = FinishCertify(final_job, *p, map, c);
    speed.reset();
  }
  nlohmann::json& j = out->certificate;
  if (speed && *speed <= v_max) {
    record["status"] = "certified";
    record["lambda"] = lambda;
    record["certified_speed"] = *speed;
    record["detail"] = "at lambda = " + FormatDouble(lambda) + " the certified sup |f| is " + FormatDouble(*speed) +
                       " <= " + FormatDouble(v_max) + "; plan --certificate runs at this lambda";
  } else {
    record["status"] = "inconclusive";
    record["lambda"] = nullptr;
    record["detail"] = u1 ? "the certified speed bound did not fall below max_speed"
                          : "no certified speed bound at lambda = 1 (the safety verdict is " +
                                std::string(verify::VerdictName(at_one.verdict)) +
                                "): no lambda can be derived; this certificate is at lambda = 1";
    if (j.value("verdict", "") == "certified") {
      if (!j.contains("safety_verdict")) j["safety_verdict"] = "certified";
      j["verdict"] = "inconclusive";
      j["explanation"] = j.value("explanation", "") + "; max_speed: " + record["detail"].get<std::string>();
      out->exit_code = 2;
    }
  }
  j["properties"]["max_speed"] = record;
  if (j.contains("options") && j["options"].is_object()) j["options"]["max_speed"] = v_max;
  std::ostringstream line;
  line << out->summary;
  if (speed && *speed <= v_max)
    line << "; --max-speed " << FormatDouble(v_max) << ": lambda = " << FormatDouble(lambda) << " (certified speed "
         << FormatDouble(*speed) << ")";
  if (speed && *speed <= v_max && j.contains("typical_path")) {
    // The robot's time scale, one clause (reports/typical_path.h).
    char t[160];
    std::snprintf(t, sizeof t, "; paths cover 99%% of their way in %.4g s (ln(100) / lambda)",
                  j["typical_path"]["z_line_99_percent_time"].get<double>());
    line << t << ", or plan --speed-limit " << FormatDouble(v_max) << " for the same paths at up to "
         << FormatDouble(v_max) << " without slowing them";
  }
  out->summary = line.str();
  return std::move(*out);
}

}  // namespace

CertifyOutcome RunCertify(const CertifyJob& job, const DiffeoMap& map, const std::string& model_sha256) {
  std::unique_ptr<tbb::global_control> threads;
  if (job.threads > 0)
    threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, job.threads);
  if (job.property.max_speed) return RunCertifyForSpeed(job, map, model_sha256);
  const std::unique_ptr<PreparedCertify> prepared = PrepareCertify(job, map, model_sha256);
  return FinishCertify(job, *prepared, map, verify::Certify(prepared->request));
}

CertifyOutcome FinishCertify(const CertifyJob& job, const PreparedCertify& prepared, const DiffeoMap& map,
                             const verify::Certificate& cert) {
  const PropertySpec& p = job.property;
  const bool corridor = prepared.corridor;
  const double lambda = prepared.lambda;
  const std::string& default_center_source = prepared.default_center_source;
  nlohmann::json j = reports::CertificateToJson(cert, prepared.inputs);
  if (!default_center_source.empty()) j["center_point_source"] = default_center_source;
  if (!prepared.robot.is_null()) j["robot"] = prepared.robot;
  if (!job.property_path.empty()) j["property_file"] = {{"path", job.property_path}, {"sha256", job.property_sha256}};
  if (!p.name.empty()) j["property_name"] = p.name;
  if (!p.description.empty()) j["property_description"] = p.description;
  const std::string unit = p.world_unit.value_or(corridor ? "m" : "");
  if (!unit.empty()) j["world_unit"] = unit;
  j["lambda"] = lambda;

  // The safety proof's own verdict, when the gates changed it. With a sphere
  // world the clearance covers only the rings assigned to the exterior: X' is
  // safe only once the disks' conditions (2) and (3) are proved too.
  const verify::Verdict disks = cert.sphere_world ? cert.sphere_world->status : verify::Verdict::kCertified;
  const verify::Verdict safety =
      cert.center_status == verify::Verdict::kViolated || cert.clearance_status == verify::Verdict::kViolated ||
              (cert.data && cert.data_status == verify::Verdict::kViolated) || disks == verify::Verdict::kViolated
          ? verify::Verdict::kViolated
      : cert.clearance_status == verify::Verdict::kCertified && cert.center_status == verify::Verdict::kCertified &&
              disks == verify::Verdict::kCertified
          ? verify::Verdict::kCertified
          : verify::Verdict::kInconclusive;
  if (safety != cert.verdict) j["safety_verdict"] = verify::VerdictName(safety);

  // A property that was not run is listed as skipped, so reports show it.
  nlohmann::json& props = j["properties"];
  const std::string safety_word = verify::VerdictName(safety);
  auto not_run = [&](bool requested) {
    return !requested ? std::string("not requested") : "not measured: the safety verdict is " + safety_word;
  };
  // With a sphere world, X' = g^{-1}(Z): the straight-line statements are
  // about g^{-1}(B) and are not measured yet (the coverage is proved for X').
  const bool sphere = props.contains("sphere_world");
  const std::string not_for_sphere =
      "not measured with a sphere world yet (it concerns g^{-1}(B), not X' = g^{-1}(Z); docs/sphere-worlds.md)";
  auto not_run_ball = [&](bool requested) { return sphere && requested ? not_for_sphere : not_run(requested); };
  if (!props.contains("coverage"))
    props["coverage"] = SkippedProperty(
        "area(X') / area(X_safe)",
        sphere && job.measure_coverage && safety == verify::Verdict::kCertified
            ? "not proved: with a sphere world the coverage of X' = g^{-1}(Z) is proved from the local constants' "
              "region enumeration (the ball's and every disk's), which did not complete or did not run "
              "(docs/sphere-worlds.md)"
            : not_run(job.measure_coverage));
  for (const char* name : {"lipschitz", "velocity", "stability", "barrier"})
    if (!props.contains(name))
      props[name] =
          SkippedProperty(std::string("certified local constants: ") + name, not_run(job.measure_local_bounds));
  if (!props.contains("gradient_flow"))
    props["gradient_flow"] = SkippedProperty("S9: gradient flow against natural gradient flow on the boundary of X'",
                                             not_run_ball(job.compare_gradient_flows));
  if (p.goal_speed_bound && !props.contains("moving_goal")) {
    // On a certified X' it is missing only for want of a certified kappa: say so.
    const std::string why = sphere ? not_for_sphere
                            : safety != verify::Verdict::kCertified
                                ? not_run(true)
                                : "not computed: Thm 2's tracking bound needs the certified kappa, and "
                                  "properties.stability is " +
                                      props["stability"].value("status", std::string("absent"));
    props["moving_goal"] = SkippedProperty("S7: tracking a moving goal", why);
  }

  if (job.figures) {
    reports::FigureInputs f;
    f.map = &map;
    f.safe_set = &prepared.safe_set;
    f.normalization = prepared.request.normalization;
    f.center = cert.center;
    f.radius = cert.radius;
    f.training_goal_world = cert.center_point_world;
    f.extra_goals_world = p.goals;
    if (f.extra_goals_world.empty() && corridor) f.extra_goals_world = {geometry::CorridorScenario::UnseenGoal()};
    f.witness_world = cert.clearance.witness.x_world;
    f.witness_edge = cert.clearance.witness.edge;
    f.witness_t = cert.clearance.witness.t;
    f.lambda = lambda;
    f.draw_ball_preimage = !cert.coverage || !cert.coverage->polygon;  // a sphere world's proof has no polygon
    f.violated = cert.verdict == verify::Verdict::kViolated;
    if (cert.sphere_world)
      for (const verify::SphereDiskResult& d : cert.sphere_world->disks) {
        f.sphere_world.disks.push_back(d.disk);
        f.sphere_holes.push_back(d.hole);
      }
    if (job.progress) job.progress(verify::ProgressUpdate{"figures", 0, 0, NAN, NAN});
    const nlohmann::json figures = reports::ComputeFigureData(f);
    for (const auto& [k, v] : figures.items()) j["figures"][k] = v;
  }

  // Where the centre came from, when the verdict turns on it (a default of the
  // model's off this map reads as a broken model otherwise).
  if (cert.center_status != verify::Verdict::kCertified && prepared.inputs.options.contains("center_source"))
    j["explanation"] = j.value("explanation", "") + "; the centre came from " +
                       prepared.inputs.options["center_source"].get<std::string>();

  Gates measured;
  measured.min_coverage = p.gates.min_coverage;
  ApplyGates(measured, &j);
  for (auto& [name, g] : props.items())  // every gate says plainly whether it passed
    if (name.rfind("gate_", 0) == 0 && g.is_object() && !g.contains("passed")) {
      const std::string s = g.value("status", "");
      g["passed"] = s == "certified"  ? nlohmann::json(true)
                    : s == "violated" ? nlohmann::json(false)
                                      : nlohmann::json(nullptr);
    }

  // How long paths take at this lambda, in seconds (reports/typical_path.h).
  if (nlohmann::json t = reports::TypicalPathJson(j); !t.is_null()) j["typical_path"] = std::move(t);
  if (job.reproducible) reports::RemoveTimings(&j);

  CertifyOutcome out;
  const std::string final_verdict = j["verdict"];
  out.exit_code = final_verdict == "certified" ? 0 : final_verdict == "violated" ? 1 : 2;
  std::ostringstream line;
  // The radius as a claim: safe at r is safe below it (rounded down), violated at r is violated above it (up).
  // Certified: not above the proved clearance; violated: not below the witness's distance.
  const std::string shown_safety = j.value("safety_verdict", final_verdict);
  const std::string radius = shown_safety == "certified" && cert.clearance.proved
                                 ? FormatRoundedWithin(cert.radius, Rounding::kDown, cert.clearance.lower_bound, 10)
                             : shown_safety == "violated" && cert.clearance_status == verify::Verdict::kViolated
                                 ? FormatRoundedWithin(cert.radius, Rounding::kUp, cert.clearance.upper_bound, 10)
                                 : FormatRounded(cert.radius, Rounding::kNearest, 10);
  line << final_verdict << " at radius " << radius << " (" << j.value("explanation", "") << ")";
  if (const auto advice = reports::AdviseCoverage(j)) {
    out.coverage_line = (advice->low ? "low coverage: " : "") + advice->text;
    line << "; " << out.coverage_line;
  }
  out.summary = line.str();
  out.certificate = std::move(j);
  return out;
}

namespace {

using nlohmann::json;

json OptionalNumber(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }
json PointJson(const Eigen::Vector2d& v) { return json::array({v.x(), v.y()}); }

const char* SafeSetKindName(SafeSetSource::Kind k) {
  switch (k) {
    case SafeSetSource::Kind::kFile:
      return "file";
    case SafeSetSource::Kind::kWkt:
      return "wkt";
    case SafeSetSource::Kind::kGeoJson:
      return "geojson";
    case SafeSetSource::Kind::kScenario:
      return "scenario";
  }
  return "?";
}

}  // namespace

json CertifyJobToJson(const CertifyJob& job) {
  const PropertySpec& p = job.property;
  json spec;
  spec["name"] = p.name;
  spec["description"] = p.description;
  spec["safe_set"] =
      p.safe_set ? json{{"kind", SafeSetKindName(p.safe_set->kind)}, {"text", p.safe_set->text}} : json(nullptr);
  spec["input_scale"] = p.input_scale ? json(*p.input_scale) : json(nullptr);
  spec["input_offset"] = p.input_offset ? json(*p.input_offset) : json(nullptr);
  spec["center_point"] = p.center_point ? PointJson(*p.center_point) : json(nullptr);
  spec["center"] = p.center ? PointJson(*p.center) : json(nullptr);
  spec["radius_max"] = p.radius_max;
  spec["radius"] = OptionalNumber(p.radius);
  spec["lambda"] = OptionalNumber(p.lambda);
  if (p.max_speed) spec["max_speed"] = *p.max_speed;
  if (p.robot_radius) spec["robot_radius"] = *p.robot_radius;
  spec["goal_speed_bound"] = OptionalNumber(p.goal_speed_bound);
  spec["method"] = p.method ? json(*p.method) : json(nullptr);
  spec["tolerance"] = OptionalNumber(p.tolerance);
  spec["data"] = p.data ? json(*p.data) : json(nullptr);
  spec["world_unit"] = p.world_unit ? json(*p.world_unit) : json(nullptr);
  spec["goals"] = json::array();
  for (const auto& g : p.goals) spec["goals"].push_back(PointJson(g));
  spec["gates"] = {{"min_coverage", OptionalNumber(p.gates.min_coverage)},
                   {"max_velocity", OptionalNumber(p.gates.max_velocity)},
                   {"max_kappa", OptionalNumber(p.gates.max_kappa)},
                   {"min_sigma", OptionalNumber(p.gates.min_sigma)}};
  return {{"model", job.model},
          {"property", spec},
          {"property_path", job.property_path},
          {"property_sha256", job.property_sha256},
          {"center_given_by", job.center_given_by},
          {"run_search", job.run_search},
          {"full_search", job.full_search},
          {"measure_coverage", job.measure_coverage},
          {"measure_local_bounds", job.measure_local_bounds},
          {"figures", job.figures},
          {"compare_gradient_flows", job.compare_gradient_flows},
          {"reproducible", job.reproducible}};
}

CertifyJob CertifyJobFromJson(const json& j, const std::string& source) {
  CertifyJob job;
  std::string at = "job";
  try {
    auto number = [](const json& v) {
      return v.is_null() ? std::optional<double>() : std::optional<double>(v.get<double>());
    };
    auto text = [](const json& v) {
      return v.is_null() ? std::optional<std::string>() : std::optional<std::string>(v.get<std::string>());
    };
    auto point = [](const json& v) {
      if (!v.is_array() || v.size() != 2) throw std::invalid_argument("expected a point [x, y]");
      return Eigen::Vector2d(v.at(0).get<double>(), v.at(1).get<double>());
    };
    for (const char* k : {"model", "property_path", "property_sha256", "run_search", "full_search", "measure_coverage",
                          "measure_local_bounds", "figures", "compare_gradient_flows", "reproducible", "property"})
      if (!j.contains(k)) throw std::invalid_argument(std::string("missing ") + k);
    job.model = j.at("model").get<std::string>();
    job.property_path = j.at("property_path").get<std::string>();
    job.property_sha256 = j.at("property_sha256").get<std::string>();
    if (j.contains("center_given_by")) job.center_given_by = j.at("center_given_by").get<std::string>();
    job.run_search = j.at("run_search").get<bool>();
    job.full_search = j.at("full_search").get<bool>();
    job.measure_coverage = j.at("measure_coverage").get<bool>();
    job.measure_local_bounds = j.at("measure_local_bounds").get<bool>();
    job.figures = j.at("figures").get<bool>();
    job.compare_gradient_flows = j.at("compare_gradient_flows").get<bool>();
    job.reproducible = j.at("reproducible").get<bool>();
    at = "job.property";
    const json& s = j.at("property");
    PropertySpec& p = job.property;
    p.name = s.at("name").get<std::string>();
    p.description = s.at("description").get<std::string>();
    if (!s.at("safe_set").is_null()) {
      const std::string kind = s.at("safe_set").at("kind").get<std::string>();
      SafeSetSource src;
      src.kind = kind == "file"       ? SafeSetSource::Kind::kFile
                 : kind == "wkt"      ? SafeSetSource::Kind::kWkt
                 : kind == "geojson"  ? SafeSetSource::Kind::kGeoJson
                 : kind == "scenario" ? SafeSetSource::Kind::kScenario
                                      : throw std::invalid_argument("unknown safe_set kind \"" + kind + "\"");
      src.text = s.at("safe_set").at("text").get<std::string>();
      p.safe_set = src;
    }
    if (!s.at("input_scale").is_null()) p.input_scale = s.at("input_scale").get<std::vector<double>>();
    if (!s.at("input_offset").is_null()) p.input_offset = s.at("input_offset").get<std::vector<double>>();
    if (!s.at("center_point").is_null()) p.center_point = point(s.at("center_point"));
    if (!s.at("center").is_null()) p.center = point(s.at("center"));
    p.radius_max = s.at("radius_max").get<bool>();
    p.radius = number(s.at("radius"));
    p.lambda = number(s.at("lambda"));
    if (s.contains("max_speed")) p.max_speed = number(s.at("max_speed"));
    if (s.contains("robot_radius")) p.robot_radius = number(s.at("robot_radius"));
    p.goal_speed_bound = number(s.at("goal_speed_bound"));
    p.method = text(s.at("method"));
    p.tolerance = number(s.at("tolerance"));
    p.data = text(s.at("data"));
    p.world_unit = text(s.at("world_unit"));
    for (const auto& g : s.at("goals")) p.goals.push_back(point(g));
    const json& g = s.at("gates");
    p.gates.min_coverage = number(g.at("min_coverage"));
    p.gates.max_velocity = number(g.at("max_velocity"));
    p.gates.max_kappa = number(g.at("max_kappa"));
    p.gates.min_sigma = number(g.at("min_sigma"));
  } catch (const json::exception& e) {
    ThrowDataError(source + ": " + at + ": " + std::string(e.what()).substr(0, 120));
  } catch (const std::invalid_argument& e) {
    ThrowDataError(source + ": " + at + ": " + e.what());
  }
  return job;
}

}  // namespace diffeocert::api
