#include <diffeocert/train/config.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <vector>

#include <diffeocert/src/error.h>
#include <diffeocert/src/safetensors.h>

namespace diffeocert::train {

using json = nlohmann::json;

namespace {

// ---------------------------------------------------------------------------
// Checks: each returns nullptr when the value is fine, else what is wrong.
template <typename T>
auto AtLeast(T lo, const char* what) {
  return [=](const T& x) -> const char* { return x >= lo ? nullptr : what; };
}
template <typename T>
auto Between(T lo, T hi, const char* what) {
  return [=](const T& x) -> const char* { return x >= lo && x <= hi ? nullptr : what; };
}
// Stated limits (docs/bad-inputs.md): beyond them a run would not end or not
// fit in memory (depth 100000 ran past 60 s before its first epoch; 2^31 - 1
// samples or units [100000000] ended in bad_alloc).
constexpr int kMaxDepth = 256;
constexpr int kMaxUnits = 4096;
constexpr std::size_t kMaxSublayers = 16;
constexpr int kMaxSamples = 10'000'000;
auto FinitePositive() {
  return [](const double& x) -> const char* { return std::isfinite(x) && x > 0 ? nullptr : "must be finite and > 0"; };
}
auto FiniteNonNegative() {
  return
      [](const double& x) -> const char* { return std::isfinite(x) && x >= 0 ? nullptr : "must be finite and >= 0"; };
}
auto Fraction() {
  return [](const double& x) -> const char* { return x >= 0 && x <= 1 ? nullptr : "must be in [0, 1]"; };
}
auto Beta() {
  return [](const double& x) -> const char* { return x >= 0 && x < 1 ? nullptr : "must be in [0, 1)"; };
}
auto Anything() {
  return [](const auto&) -> const char* { return nullptr; };
}

// ---------------------------------------------------------------------------
// THE FIELD TABLE. Every configuration field appears here once, with its JSON
// name and its check; the visitors below validate, write and read through it.
// `C` is TrainConfig or const TrainConfig.
template <typename D, typename V>
void DataFields(D& d, V& v) {
  v("labels", d.labels, Anything());
  v("safe_samples", d.safe_samples, Between(1, kMaxSamples, "must be in [1, 10000000]"));
  v("boundary_samples", d.boundary_samples, Between(0, kMaxSamples, "must be in [0, 10000000]"));
  v("outside_samples", d.outside_samples, Between(0, kMaxSamples, "must be in [0, 10000000]"));
  v("near_boundary_samples", d.near_boundary_samples, Between(0, kMaxSamples, "must be in [0, 10000000]"));
  v("near_boundary_band", d.near_boundary_band, FinitePositive());
  v("box", d.box, [](const std::optional<Box>& b) -> const char* {
    if (!b) return nullptr;
    return b->lo.allFinite() && b->hi.allFinite() && (b->lo.array() < b->hi.array()).all()
               ? nullptr
               : "needs finite corners with lo < hi";
  });
  v("rrt_step", d.rrt_step, FinitePositive());
  v("rrt_max_iterations", d.rrt_max_iterations, AtLeast<int64_t>(0, "must be >= 0"));
  v("seed", d.seed, Anything());
}

template <typename S, typename V>
void SphereWorldFields(S& s, V& v) {
  v("enabled", s.enabled, Anything());
  v("margin", s.margin, FinitePositive());
  v("weight", s.weight, FiniteNonNegative());
  v("radius_scale", s.radius_scale, FinitePositive());
  v("penalty_ramp_epochs", s.penalty_ramp_epochs, AtLeast(0, "must be >= 0"));
  v("disk_penalty", s.disk_penalty, [](const std::string& x) -> const char* {
    return x == "recorded" || x == "planned" ? nullptr : "expected \"recorded\" or \"planned\"";
  });
}

template <typename C, typename V>
void ConfigFields(C& c, V& v) {
  v.Fixed("model", "bilipnet", "only \"bilipnet\" is supported");
  v.Fixed("variant", "logmu-logtau", "only \"logmu-logtau\" is trained");
  v.Fixed("activation", "relu", "only \"relu\" is supported");
  // Model.
  v("depth", c.depth, Between(1, kMaxDepth, "must be in [1, 256]"));
  v("units", c.units, [](const std::vector<int>& u) -> const char* {
    if (u.empty()) return "needs at least one sublayer";
    if (u.size() > kMaxSublayers) return "at most 16 sublayers";
    for (int x : u)
      if (x < 1 || x > kMaxUnits) return "every entry must be in [1, 4096]";
    return nullptr;
  });
  v("init_mu", c.init_mu, FinitePositive());
  v("init_nu", c.init_nu, [&c](const double& x) -> const char* {
    return std::isfinite(x) && x > c.init_mu ? nullptr : "must be finite and > init_mu";
  });
  // Optimiser.
  v("epochs", c.epochs, AtLeast(1, "must be >= 1"));
  v("batch_size", c.batch_size, AtLeast(1, "must be >= 1"));
  v("peak_learning_rate", c.peak_learning_rate, FinitePositive());
  v("warmup_fraction", c.warmup_fraction, Fraction());
  v("initial_div_factor", c.initial_div_factor, AtLeast(1.0, "must be >= 1"));
  v("final_div_factor", c.final_div_factor, AtLeast(1.0, "must be >= 1"));
  v("adam_beta1", c.adam_beta1, Beta());
  v("adam_beta2", c.adam_beta2, Beta());
  v("adam_epsilon", c.adam_epsilon, FinitePositive());
  v("seed", c.seed, Anything());
  v("threads", c.threads, AtLeast(1, "must be >= 1"));
  // Loss.
  v("unsafe_delta", c.unsafe_delta, FinitePositive());
  v("label_power", c.label_power, FinitePositive());
  v("safe_weight", c.safe_weight, FiniteNonNegative());
  v("unsafe_weight", c.unsafe_weight, FiniteNonNegative());
  // Distortion control.
  v("kappa_cap", c.kappa_cap, [](const double& x) -> const char* {
    return x == 0 || (std::isfinite(x) && x > 1) ? nullptr : "must be 0 (no cap) or finite and > 1";
  });
  v("distortion_weight", c.distortion_weight, FiniteNonNegative());
  v("distortion_target", c.distortion_target,
    [](const double& x) -> const char* { return std::isfinite(x) && x >= 1 ? nullptr : "must be finite and >= 1"; });
  v("distortion_batch", c.distortion_batch, AtLeast(1, "must be >= 1"));
  v("distortion_points", c.distortion_points, [](const std::string& s) -> const char* {
    return s == "safe" || s == "all" ? nullptr : "expected \"safe\" or \"all\"";
  });
  // Demonstrations.
  v("demo_weight", c.demo_weight, FiniteNonNegative());
  v("demo_goals", c.demo_goals, AtLeast(1, "must be >= 1"));
  v("demo_points", c.demo_points, AtLeast(1, "must be >= 1"));
  v("demo_batch", c.demo_batch, AtLeast(1, "must be >= 1"));
  // Sphere world.
  v.Nested("sphere_world", c.sphere_world, [](auto& s, auto& sv) { SphereWorldFields(s, sv); });
  // Data and coordinates.
  v("safe_set", c.safe_set,
    [](const std::string& s) -> const char* { return s.empty() ? "must not be empty" : nullptr; });
  v("data_file", c.data_file, Anything());
  v("robot_radius", c.robot_radius, FiniteNonNegative());
  v.Nested("data", c.data, [](auto& d, auto& dv) { DataFields(d, dv); });
  v("goal_world", c.goal_world,
    [](const Eigen::Vector2d& g) -> const char* { return g.allFinite() ? nullptr : "must be finite"; });
  v("normalization", c.normalization, [](const Normalization& n) -> const char* {
    if (n.scale.size() != 2 || n.offset.size() != 2) return "needs 2 scales and 2 offsets";
    if (!n.scale.allFinite() || !n.offset.allFinite() || (n.scale.array() == 0).any())
      return "scales must be finite and non-zero, offsets finite";
    return nullptr;
  });
  // Monitoring.
  v("log_every", c.log_every, AtLeast(1, "must be >= 1"));
  v("coverage_every", c.coverage_every, AtLeast(0, "must be >= 0"));
  v("coverage_boundary_samples", c.coverage_boundary_samples, Between(1, kMaxSamples, "must be in [1, 10000000]"));
  v("coverage_grid_step", c.coverage_grid_step, FinitePositive());
}

// ---------------------------------------------------------------------------
// Visitor 1: validation.
struct Validator {
  std::string prefix;
  template <typename T, typename Check>
  void operator()(const char* name, const T& value, Check check) const {
    if (const char* what = check(value)) ThrowUsageError("train config: " + prefix + name + ": " + what);
  }
  void Fixed(const char*, const char*, const char*) const {}
  template <typename T, typename Fn>
  void Nested(const char* name, const T& value, Fn fn) const {
    Validator inner{prefix + name + "."};
    fn(value, inner);
  }
};

// Visitor 2: to JSON.
json ToJson(bool x) { return x; }
json ToJson(int x) { return x; }
json ToJson(int64_t x) { return x; }
json ToJson(uint64_t x) { return x; }
json ToJson(double x) { return x; }
json ToJson(const std::string& x) { return x; }
json ToJson(const std::vector<int>& x) { return x; }
json ToJson(const Eigen::Vector2d& x) { return json::array({x.x(), x.y()}); }
json ToJson(LabelSource s) { return LabelSourceName(s); }
json ToJson(const std::optional<Box>& b) {
  if (!b) return nullptr;
  return json{{"lo", {b->lo.x(), b->lo.y()}}, {"hi", {b->hi.x(), b->hi.y()}}};
}
json ToJson(const Normalization& n) {
  return json{{"scale", {n.scale(0), n.scale(1)}}, {"offset", {n.offset(0), n.offset(1)}}};
}

struct Writer {
  json* out;
  template <typename T, typename Check>
  void operator()(const char* name, const T& value, Check) const {
    (*out)[name] = ToJson(value);
  }
  void Fixed(const char* name, const char* value, const char*) const { (*out)[name] = value; }
  template <typename T, typename Fn>
  void Nested(const char* name, const T& value, Fn fn) const {
    json inner = json::object();
    Writer w{&inner};
    fn(value, w);
    (*out)[name] = inner;
  }
};

// Visitor 3: from JSON (strict: unknown keys and wrong types are errors).
[[noreturn]] void JsonFail(const std::string& source, const std::string& key, const std::string& what) {
  // Keys come from the file: printed escaped (a newline in one would make two lines).
  ThrowDataError(source + ": " + Printable(key, 256) + ": " + what);
}

struct Where {
  const std::string& source;
  std::string key;
  [[noreturn]] void Fail(const std::string& what) const { JsonFail(source, key, what); }
};

double NumberFrom(const json& j, const Where& w) {
  if (!j.is_number()) w.Fail("expected a number");
  return j.get<double>();
}
int64_t IntegerFrom(const json& j, const Where& w) {
  if (!j.is_number_integer()) w.Fail("expected an integer");
  if (j.is_number_unsigned() && j.get<uint64_t>() > static_cast<uint64_t>(INT64_MAX)) w.Fail("integer too large");
  return j.get<int64_t>();
}
std::vector<double> NumbersFrom(const json& j, const Where& w) {
  if (!j.is_array()) w.Fail("expected an array of numbers");
  std::vector<double> v;
  for (const auto& e : j) v.push_back(NumberFrom(e, w));
  return v;
}
Eigen::Vector2d PointFrom(const json& j, const Where& w) {
  const std::vector<double> v = NumbersFrom(j, w);
  if (v.size() != 2) w.Fail("expected [x, y]");
  return Eigen::Vector2d(v[0], v[1]);
}

void Read(const json& j, const Where& w, double* out) { *out = NumberFrom(j, w); }
void Read(const json& j, const Where& w, bool* out) {
  if (!j.is_boolean()) w.Fail("expected true or false");
  *out = j.get<bool>();
}
void Read(const json& j, const Where& w, int64_t* out) { *out = IntegerFrom(j, w); }
void Read(const json& j, const Where& w, int* out) {
  const int64_t v = IntegerFrom(j, w);
  if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) w.Fail("integer out of range");
  *out = static_cast<int>(v);
}
void Read(const json& j, const Where& w, uint64_t* out) {
  if (j.is_number_unsigned()) {
    *out = j.get<uint64_t>();
    return;
  }
  if (!j.is_number_integer() || j.get<int64_t>() < 0) w.Fail("expected a non-negative integer");
  *out = static_cast<uint64_t>(j.get<int64_t>());
}
void Read(const json& j, const Where& w, std::string* out) {
  if (!j.is_string()) w.Fail("expected a string");
  *out = j.get<std::string>();
}
void Read(const json& j, const Where& w, std::vector<int>* out) {
  if (!j.is_array()) w.Fail("expected an array of integers");
  out->clear();
  for (const auto& e : j) {
    int v;
    Read(e, w, &v);
    out->push_back(v);
  }
}
void Read(const json& j, const Where& w, Eigen::Vector2d* out) { *out = PointFrom(j, w); }
void Read(const json& j, const Where& w, LabelSource* out) {
  std::string s;
  Read(j, w, &s);
  if (s != "rrt" && s != "geodesic") w.Fail("expected \"rrt\" or \"geodesic\"");
  *out = ParseLabelSource(s);
}
void Read(const json& j, const Where& w, std::optional<Box>* out) {
  if (j.is_null()) {
    out->reset();
    return;
  }
  if (!j.is_object() || !j.contains("lo") || !j.contains("hi") || j.size() != 2)
    w.Fail("expected {\"lo\": [x, y], \"hi\": [x, y]} or null");
  *out = Box{PointFrom(j["lo"], Where{w.source, w.key + ".lo"}), PointFrom(j["hi"], Where{w.source, w.key + ".hi"})};
}
void Read(const json& j, const Where& w, Normalization* out) {
  if (!j.is_object()) w.Fail("expected {\"scale\": [..], \"offset\": [..]}");
  for (const auto& [k, v] : j.items())
    if (k != "scale" && k != "offset") JsonFail(w.source, w.key + "." + k, "unknown key");
  std::vector<double> scale = {1.0 / 16.0}, offset = {0.5};
  if (j.contains("scale")) scale = NumbersFrom(j["scale"], Where{w.source, w.key + ".scale"});
  if (j.contains("offset")) offset = NumbersFrom(j["offset"], Where{w.source, w.key + ".offset"});
  try {
    *out = Normalization::FromLists(scale, offset, 2);
  } catch (const Error& e) {
    w.Fail(e.what());
  }
}

struct Reader {
  const json& in;
  const std::string& source;
  std::string prefix;
  std::set<std::string> seen;

  template <typename T, typename Check>
  void operator()(const char* name, T& value, Check) {
    seen.insert(name);
    if (in.contains(name)) Read(in[name], Where{source, prefix + name}, &value);
  }
  void Fixed(const char* name, const char* value, const char* what) {
    seen.insert(name);
    if (!in.contains(name)) return;
    std::string s;
    Read(in[name], Where{source, prefix + name}, &s);
    if (s != value) JsonFail(source, prefix + name, what);
  }
  template <typename T, typename Fn>
  void Nested(const char* name, T& value, Fn fn) {
    seen.insert(name);
    if (!in.contains(name)) return;
    const json& j = in[name];
    if (!j.is_object()) JsonFail(source, prefix + name, "expected an object");
    Reader inner{j, source, prefix + name + "."};
    fn(value, inner);
    inner.RejectUnknown();
  }
  void RejectUnknown() const {
    for (const auto& [key, v] : in.items())
      if (!seen.count(key)) JsonFail(source, prefix + key, "unknown key");
  }
};

TrainConfig FromJsonObject(json j, const std::string& source) {
  if (!j.is_object()) ThrowDataError(source + ": expected a JSON object");
  j.erase("_doc");  // the field descriptions of `train --write-config` (train/own_map.h)
  TrainConfig c;
  Reader r{j, source, ""};
  ConfigFields(c, r);
  r.RejectUnknown();
  try {
    c.Validate();
  } catch (const Error& e) {
    ThrowDataError(source + ": " + e.what());
  }
  return c;
}

// Strict JSON, and every key once per object: nlohmann keeps the last of
// duplicates silently ("epochs": 1 then "epochs": 100000 trained 100000).
json ParseJson(const std::string& text, const std::string& source) {
  struct Object {
    std::string path;  // "data." for the object under "data"
    std::set<std::string> keys;
    std::string last_key;
  };
  std::vector<Object> open;
  std::string duplicate;
  const json::parser_callback_t check = [&](int, json::parse_event_t event, json& parsed) {
    if (event == json::parse_event_t::object_start) {
      open.push_back({open.empty() ? "" : open.back().path + open.back().last_key + ".", {}, ""});
    } else if (event == json::parse_event_t::object_end) {
      if (!open.empty()) open.pop_back();
    } else if (event == json::parse_event_t::key && !open.empty()) {
      Object& o = open.back();
      o.last_key = parsed.get<std::string>();
      if (!o.keys.insert(o.last_key).second && duplicate.empty()) duplicate = o.path + o.last_key;
    }
    return true;
  };
  json j;
  try {
    j = json::parse(text, check);
  } catch (const json::exception& e) {
    ThrowDataError(source + ": not valid JSON (" + std::string(e.what()) + ")");
  }
  if (!duplicate.empty()) JsonFail(source, duplicate, "given twice (JSON keys must be unique)");
  return j;
}

}  // namespace

// ---------------------------------------------------------------------------
DataGenerationOptions DefaultTrainingData() {
  DataGenerationOptions d;
  d.labels = LabelSource::kGeodesic;
  d.safe_samples = 5000;
  d.boundary_samples = 5000;
  d.outside_samples = 2000;
  d.near_boundary_samples = 2000;
  d.near_boundary_band = 0.3;
  d.seed = 1;
  return d;
}

void TrainConfig::Validate() const {
  Validator v;
  ConfigFields(*this, v);
}

std::string TrainConfigToJson(const TrainConfig& config, int indent) {
  json j = json::object();
  Writer w{&j};
  ConfigFields(config, w);
  return j.dump(indent);
}

std::string RecordedTrainConfigJson(const TrainConfig& config) {
  json j = json::object();
  Writer w{&j};
  ConfigFields(config, w);
  j.erase("threads");
  // A point robot's record stays what it was before the field existed (the
  // models trained without it keep their metadata byte for byte).
  if (config.robot_radius == 0) j.erase("robot_radius");
  return j.dump();
}

TrainConfig TrainConfigFromJson(const std::string& text, const std::string& source) {
  return FromJsonObject(ParseJson(text, source), source);
}

TrainConfig ReadTrainConfig(const std::string& path) { return TrainConfigFromJson(ReadFileToString(path), path); }

TrainConfig MergeTrainConfig(const TrainConfig& config, const std::string& overrides, const std::string& source) {
  const json patch = ParseJson(overrides, source);
  if (!patch.is_object()) ThrowDataError(source + ": expected a JSON object");
  json j = json::parse(TrainConfigToJson(config, -1));
  j.merge_patch(patch);
  return FromJsonObject(j, source);
}

double LogTauUpperBound(const TrainConfig& config) {
  if (config.kappa_cap == 0) return std::numeric_limits<double>::infinity();
  const double bound = std::log(config.kappa_cap) / config.depth;
  float f = static_cast<float>(bound);
  while (static_cast<double>(f) > bound) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
  return static_cast<double>(f);
}

}  // namespace diffeocert::train
