#include "api/certify_job.h"

#include <tbb/global_control.h>

#include <cmath>
#include <cstdio>
#include <iomanip>
#include <memory>
#include <optional>
#include <sstream>

#include "geometry/safe_set.h"
#include "reports/certificate_json.h"
#include "reports/figure_data.h"
#include "src/bilipnet.h"
#include "src/error.h"
#include "src/labelled_data.h"
#include "src/load_map.h"
#include "src/safetensors.h"
#include "verify/certificate.h"

namespace diffeocert::api {

namespace {

nlohmann::json Vec(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

// __metadata__ of a BiLipNet file (empty for other maps).
const std::map<std::string, std::string>* Metadata(const DiffeoMap& map) {
  const auto* net = dynamic_cast<const BiLipNet*>(&map);
  return net ? &net->params().metadata : nullptr;
}

// A JSON value from the model's metadata: key `key` itself (what
// diffeocert.export_flax writes), else the same key inside the training
// config that `diffeocert train` records. Malformed metadata is an error.
std::optional<nlohmann::json> MetadataJson(const DiffeoMap& map, const std::string& key, const std::string& model) {
  const auto* meta = Metadata(map);
  if (!meta) return std::nullopt;
  auto parse = [&](const std::string& name, const std::string& text) {
    try {
      return nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception&) {
      ThrowDataError(model + ": __metadata__ " + name + " is not valid JSON");
    }
  };
  if (auto it = meta->find(key); it != meta->end()) return parse(key, it->second);
  if (auto it = meta->find("diffeocert_train_config"); it != meta->end()) {
    const nlohmann::json config = parse("diffeocert_train_config", it->second);
    if (config.is_object() && config.contains(key)) return config[key];
  }
  return std::nullopt;
}

std::vector<double> NumberList(const nlohmann::json& j, const std::string& what) {
  if (j.is_number()) return {j.get<double>()};
  if (!j.is_array() || j.empty()) ThrowDataError(what + ": expected a number or a list of numbers");
  std::vector<double> out;
  for (const auto& e : j) {
    if (!e.is_number()) ThrowDataError(what + ": expected numbers");
    out.push_back(e.get<double>());
  }
  return out;
}

Eigen::Vector2d PointFrom(const nlohmann::json& j, const std::string& what) {
  const std::vector<double> v = NumberList(j, what);
  if (v.size() != 2) ThrowDataError(what + ": expected a point [x, y]");
  return {v[0], v[1]};
}

geometry::SafeSet LoadSafeSet(const SafeSetSource& s, const std::string& property_path) {
  const std::string where = property_path.empty() ? "safe set" : property_path + ": safe_set";
  switch (s.kind) {
    case SafeSetSource::Kind::kFile: return geometry::SafeSet::ReadFile(s.text);
    case SafeSetSource::Kind::kWkt: return geometry::SafeSet::ParseWkt(s.text, where);
    case SafeSetSource::Kind::kGeoJson: return geometry::SafeSet::ParseGeoJson(s.text, where);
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

std::string Short(double v) {
  std::ostringstream o;
  o << std::setprecision(6) << v;
  return o.str();
}

// 0.981584 -> "98.16%" (two decimals: enough to read, the exact share is in "value").
std::string Percent(double share) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f%%", 100 * share);
  return buf;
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
  const std::string before = c.value("verdict", "inconclusive");           // other gates included
  const std::string safety = c.value("safety_verdict", before);            // the proof's own
  nlohmann::json& props = c["properties"];
  auto missing = [&](const std::string& what) {
    // Not measured because the safety proof did not hold, or this run did not compute it.
    return safety == "certified" ? std::pair<std::string, std::string>{"inconclusive", what + " is not in this certificate"}
                                 : std::pair<std::string, std::string>{"skipped", what + " is only measured on a certified X'"};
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
    nlohmann::json g = {{"statement", "coverage area(X') / area(X_safe) >= " + Short(m) + " (measured, not proved)"},
                        {"limit", m}, {"method", "gate"}};
    const auto* cov = At(props, {"coverage"});
    const auto v = cov && cov->value("status", "") != "skipped" ? NumberAt(*cov, {"value"}) : std::nullopt;
    if (!v) {
      const auto [status, why] = missing("the coverage measurement");
      g["status"] = status;
      g["detail"] = why;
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

CertifyOutcome RunCertify(const CertifyJob& job) {
  const auto map = LoadMap(job.model);
  const std::string sha = job.model == "shear" ? "" : Sha256Hex(ReadFileToString(job.model));
  return RunCertify(job, *map, sha);
}

CertifyOutcome RunCertify(const CertifyJob& job, const DiffeoMap& map, const std::string& model_sha256) {
  std::unique_ptr<tbb::global_control> threads;
  if (job.threads > 0)
    threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, job.threads);
  const PropertySpec& p = job.property;
  if (!p.safe_set) ThrowUsageError("certify needs a safe set (--safe-set FILE, --scenario corridor or a property file)");
  const bool corridor = p.safe_set->kind == SafeSetSource::Kind::kScenario;
  const geometry::SafeSet safe_set = LoadSafeSet(*p.safe_set, job.property_path);
  if (map.dim() != 2) ThrowUsageError("certify needs a planar map (dim 2), model has dim " + std::to_string(map.dim()));

  // Normalisation: the property (flags, file), else the model's metadata, else the scenario's.
  std::string normalization_source = "identity (default)";
  Normalization normalization = Normalization::Identity(2);
  if (corridor) {
    normalization = geometry::CorridorScenario::ModelNormalization();
    normalization_source = "scenario:corridor";
  }
  if (const auto meta = MetadataJson(map, "normalization", job.model)) {
    const std::string what = job.model + ": __metadata__ normalization";
    if (!meta->is_object() || !meta->contains("scale") || !meta->contains("offset"))
      ThrowDataError(what + ": expected {\"scale\": ..., \"offset\": ...}");
    normalization = Normalization::FromLists(NumberList((*meta)["scale"], what + ".scale"),
                                             NumberList((*meta)["offset"], what + ".offset"), 2);
    normalization_source = "model metadata";
  }
  if (p.input_scale || p.input_offset) {
    const Normalization given = Normalization::FromLists(p.input_scale.value_or(std::vector<double>{}),
                                                         p.input_offset.value_or(std::vector<double>{}), 2);
    if (p.input_scale) normalization.scale = given.scale;
    if (p.input_offset) normalization.offset = given.offset;
    normalization_source = job.property_path.empty() ? "given" : "property (" + job.property_path + ") or flags";
  }

  verify::CertifyRequest q;
  q.map = &map;
  q.safe_set = &safe_set;
  q.normalization = normalization;
  std::string center_source;
  if (p.center) {
    q.center = *p.center;
  } else if (p.center_point) {
    q.center_point_world = *p.center_point;
  } else if (const auto goal = MetadataJson(map, "goal_world", job.model)) {
    q.center_point_world = PointFrom(*goal, job.model + ": __metadata__ goal_world");
    center_source = "model metadata goal_world";
  } else if (corridor) {
    q.center_point_world = geometry::CorridorScenario::TrainingGoal();
    center_source = "scenario:corridor training goal";
  } else {
    ThrowUsageError("certify needs a centre: --center-point X,Y or --center Z1,Z2 (or center_point in the property file)");
  }
  if (p.radius) q.radius = *p.radius;
  const std::string method = p.method.value_or("auto");
  q.clearance.method = method == "exact"              ? verify::ClearanceMethod::kExact
                       : method == "branch-and-bound" ? verify::ClearanceMethod::kBranchAndBound
                       : method == "search"           ? verify::ClearanceMethod::kSearch
                       : method == "auto"             ? verify::ClearanceMethod::kAuto
                                                      : (ThrowUsageError("unknown method \"" + method + "\""),
                                                         verify::ClearanceMethod::kAuto);
  if (p.tolerance) {
    if (!(*p.tolerance > 0 && *p.tolerance < 1)) ThrowUsageError("tolerance must be in (0, 1)");
    q.clearance.branch_and_bound.tolerance = *p.tolerance;
  }
  q.clearance.run_search = job.run_search;
  q.measure_coverage = job.measure_coverage;
  q.certify_local_constants = job.measure_local_bounds;
  const double lambda = p.lambda.value_or(1.0);
  if (!(lambda > 0 && std::isfinite(lambda))) ThrowUsageError("lambda must be a finite number > 0");
  q.local_constants.lambda = lambda;
  // The gates on proved constants join the verdict in verify/; min_coverage (a
  // measurement) is applied to the certificate below.
  q.gates.max_velocity_world = p.gates.max_velocity;
  q.gates.max_kappa = p.gates.max_kappa;
  q.gates.min_sigma = p.gates.min_sigma;
  q.compare_gradient_flows = job.compare_gradient_flows;
  if (p.goal_speed_bound) {
    verify::MovingGoalOptions mg;
    mg.goal_speed_bound = *p.goal_speed_bound;
    mg.lambda = lambda;
    q.moving_goal = mg;
  }
  if (q.gates.any() && !job.measure_local_bounds)
    ThrowUsageError("the max_velocity, max_kappa and min_sigma gates need the local constants: drop --no-local-bounds");
  q.progress = job.progress;
  std::optional<LabelledData> data;
  if (p.data) {
    data = ReadLabelledData(*p.data);
    q.data = &*data;
  }
  const verify::Certificate cert = verify::Certify(q);

  reports::InputDescription in;
  in.model_path = job.model;
  in.model_sha256 = model_sha256;
  in.architecture = ArchitectureJson(map);
  in.safe_set_source = p.safe_set->Describe(job.property_path);
  in.safe_set_sha256 = Sha256Hex(safe_set.ToWkt());
  in.safe_set_area = safe_set.Area();
  in.safe_set_wkt = safe_set.ToWkt();
  in.normalization = {{"scale", Vec(normalization.scale)}, {"offset", Vec(normalization.offset)}};
  nlohmann::json j = reports::CertificateToJson(cert, in);
  j["normalization"]["source"] = normalization_source;
  if (!center_source.empty()) j["center_point_source"] = center_source;
  if (!job.property_path.empty())
    j["property_file"] = {{"path", job.property_path}, {"sha256", job.property_sha256}};
  if (!p.name.empty()) j["property_name"] = p.name;
  if (!p.description.empty()) j["property_description"] = p.description;
  const std::string unit = p.world_unit.value_or(corridor ? "m" : "");
  if (!unit.empty()) j["world_unit"] = unit;
  j["lambda"] = lambda;

  // The safety proof's own verdict, when the gates changed it.
  const verify::Verdict safety =
      cert.center_status == verify::Verdict::kViolated || cert.clearance_status == verify::Verdict::kViolated ||
              (cert.data && cert.data_status == verify::Verdict::kViolated)
          ? verify::Verdict::kViolated
      : cert.clearance_status == verify::Verdict::kCertified && cert.center_status == verify::Verdict::kCertified
          ? verify::Verdict::kCertified
          : verify::Verdict::kInconclusive;
  if (safety != cert.verdict) j["safety_verdict"] = verify::VerdictName(safety);

  // A property that was not run is listed as skipped, so reports show it.
  nlohmann::json& props = j["properties"];
  const std::string safety_word = verify::VerdictName(safety);
  auto not_run = [&](bool requested) {
    return !requested ? std::string("not requested") : "not measured: the safety verdict is " + safety_word;
  };
  if (!props.contains("coverage"))
    props["coverage"] = SkippedProperty("area(X') / area(X_safe)", not_run(job.measure_coverage));
  for (const char* name : {"lipschitz", "velocity", "stability", "barrier"})
    if (!props.contains(name))
      props[name] = SkippedProperty(std::string("certified local constants: ") + name, not_run(job.measure_local_bounds));
  if (!props.contains("gradient_flow"))
    props["gradient_flow"] = SkippedProperty("S9: gradient flow against natural gradient flow on the boundary of X'",
                                             not_run(job.compare_gradient_flows));
  if (p.goal_speed_bound && !props.contains("moving_goal"))
    props["moving_goal"] = SkippedProperty("S7: tracking a moving goal", not_run(true));

  if (job.figures) {
    reports::FigureInputs f;
    f.map = &map;
    f.safe_set = &safe_set;
    f.normalization = normalization;
    f.center = cert.center;
    f.radius = cert.radius;
    f.training_goal_world = cert.center_point_world;
    f.extra_goals_world = p.goals;
    if (f.extra_goals_world.empty() && corridor) f.extra_goals_world = {geometry::CorridorScenario::UnseenGoal()};
    f.witness_world = cert.clearance.witness.x_world;
    f.witness_edge = cert.clearance.witness.edge;
    f.witness_t = cert.clearance.witness.t;
    f.lambda = lambda;
    f.draw_ball_preimage = !cert.coverage.has_value();
    f.violated = cert.verdict == verify::Verdict::kViolated;
    if (job.progress) job.progress(verify::ProgressUpdate{"figures", 0, 0, NAN, NAN});
    const nlohmann::json figures = reports::ComputeFigureData(f);
    for (const auto& [k, v] : figures.items()) j["figures"][k] = v;
  }

  Gates measured;
  measured.min_coverage = p.gates.min_coverage;
  ApplyGates(measured, &j);
  for (auto& [name, g] : props.items())  // every gate says plainly whether it passed
    if (name.rfind("gate_", 0) == 0 && g.is_object() && !g.contains("passed")) {
      const std::string s = g.value("status", "");
      g["passed"] = s == "certified" ? nlohmann::json(true) : s == "violated" ? nlohmann::json(false) : nlohmann::json(nullptr);
    }

  CertifyOutcome out;
  const std::string final_verdict = j["verdict"];
  out.exit_code = final_verdict == "certified" ? 0 : final_verdict == "violated" ? 1 : 2;
  std::ostringstream line;
  line << final_verdict << " at radius " << std::setprecision(10) << cert.radius << " ("
       << j.value("explanation", "") << ")";
  out.summary = line.str();
  out.certificate = std::move(j);
  return out;
}

}  // namespace diffeocert::api
