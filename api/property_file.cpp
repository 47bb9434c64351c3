#include <diffeocert/api/property_file.h>

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include <diffeocert/src/error.h>
#include <diffeocert/src/file_io.h>
#include <diffeocert/src/safetensors.h>
#include <diffeocert/src/sha256.h>
#include <diffeocert/verify/methods.h>

namespace diffeocert::api {

namespace {

std::string Upper(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::toupper(c); });
  return s;
}

std::string TrimLeft(const std::string& s) {
  std::size_t i = 0;
  while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
  return s.substr(i);
}

// Reads one YAML document and reports errors as "<source>:<line>: <key>: <what>".
//
// Aliases are shared nodes in yaml-cpp: one that contains itself is a cycle,
// and nested aliases repeated (a "billion laughs") expand exponentially. A
// value copied out (inline GeoJSON) may therefore be at most kMaxDepth levels
// deep and hold at most max(kMinValueBudget, file bytes) values once aliases
// are expanded (a file without aliases holds fewer values than bytes).
constexpr int kMaxDepth = 64;
constexpr std::size_t kMinValueBudget = std::size_t{1} << 20;

class Reader {
 public:
  Reader(std::string source, std::string base_dir, std::size_t text_bytes)
      : source_(std::move(source)),
        base_dir_(std::move(base_dir)),
        value_budget_(std::max(kMinValueBudget, text_bytes)) {}

  [[noreturn]] void Fail(const YAML::Node& at, const std::string& key, const std::string& what) const {
    std::string where = source_;
    if (at.IsDefined() && at.Mark().line >= 0) where += ":" + std::to_string(at.Mark().line + 1);
    ThrowDataError(where + ": " + (key.empty() ? "" : key + ": ") + what);
  }

  double Number(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) Fail(n, key, "expected a number");
    const std::string s = n.Scalar();
    double v = 0;
    const char* begin = s.data() + (s.size() > 0 && s[0] == '+' ? 1 : 0);
    const auto [end, ec] = std::from_chars(begin, s.data() + s.size(), v);
    if (ec != std::errc() || end != s.data() + s.size() || s.empty())
      Fail(n, key, "expected a number, got \"" + s + "\"");
    if (!std::isfinite(v)) Fail(n, key, "expected a finite number, got \"" + s + "\"");
    return v;
  }

  std::string String(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) Fail(n, key, "expected a string");
    CheckUtf8(n, key, n.Scalar());
    return n.Scalar();
  }

  // Every text the certificate records must be UTF-8 (JSON, HTML, JUnit).
  void CheckUtf8(const YAML::Node& at, const std::string& key, const std::string& text) const {
    try {
      (void)nlohmann::json(text).dump();
    } catch (const nlohmann::json::type_error& e) {  // "[json.exception.type_error.316] invalid UTF-8 byte at ..."
      const std::string what = e.what();
      const std::size_t tag_end = what.find("] ");
      Fail(at, key, "not valid UTF-8 (" + (tag_end == std::string::npos ? what : what.substr(tag_end + 2)) + ")");
    }
  }

  std::vector<double> Numbers(const YAML::Node& n, const std::string& key) const {
    if (n.IsScalar()) return {Number(n, key)};
    if (!n.IsSequence() || n.size() == 0) Fail(n, key, "expected a number or a list of numbers");
    std::vector<double> out;
    for (std::size_t i = 0; i < n.size(); ++i) out.push_back(Number(n[i], key + "[" + std::to_string(i) + "]"));
    return out;
  }

  Eigen::Vector2d Point(const YAML::Node& n, const std::string& key) const {
    if (!n.IsSequence() || n.size() != 2) Fail(n, key, "expected a point [x, y]");
    return {Number(n[0], key + "[0]"), Number(n[1], key + "[1]")};
  }

  std::string Path(const YAML::Node& n, const std::string& key) const {
    const std::string p = String(n, key);
    if (p.empty()) Fail(n, key, "empty path");
    const std::filesystem::path path(p);
    return path.is_absolute() || base_dir_.empty() ? p : (std::filesystem::path(base_dir_) / path).string();
  }

  // The keys of a mapping, each once; unknown keys fail with the list of known ones.
  std::vector<std::pair<std::string, YAML::Node>> Entries(const YAML::Node& map, const std::string& key,
                                                          const std::set<std::string>& known) const {
    if (!map.IsMap()) Fail(map, key, "expected a mapping (key: value)");
    std::vector<std::pair<std::string, YAML::Node>> out;
    std::set<std::string> seen;
    for (auto it = map.begin(); it != map.end(); ++it) {
      if (!it->first.IsScalar()) Fail(it->first, key, "keys must be plain names");
      const std::string name = it->first.Scalar();
      const std::string full = key.empty() ? name : key + "." + name;
      if (!known.count(name)) {
        std::string list;
        for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
        Fail(it->first, "", "unknown key \"" + full + "\" (known: " + list + ")");
      }
      if (!seen.insert(name).second) Fail(it->first, "", "key \"" + full + "\" given twice");
      out.emplace_back(name, it->second);
    }
    return out;
  }

  // A YAML value as JSON, aliases expanded within kMaxDepth and the value budget.
  nlohmann::json ToJson(const YAML::Node& n, const std::string& key, int depth = 0) const {
    if (depth > kMaxDepth)
      Fail(n, key, "nested more than " + std::to_string(kMaxDepth) + " levels deep (an alias that contains itself?)");
    if (++values_ > value_budget_)
      Fail(n, key,
           "expands to more than " + std::to_string(value_budget_) +
               " values (aliases repeated into an exponential expansion?)");
    if (n.IsMap()) {
      nlohmann::json j = nlohmann::json::object();
      for (auto it = n.begin(); it != n.end(); ++it) {
        if (!it->first.IsScalar()) Fail(it->first, key, "keys must be plain names");
        CheckUtf8(it->first, key, it->first.Scalar());
        j[it->first.Scalar()] = ToJson(it->second, key, depth + 1);
      }
      return j;
    }
    if (n.IsSequence()) {
      nlohmann::json j = nlohmann::json::array();
      for (const auto& e : n) j.push_back(ToJson(e, key, depth + 1));
      return j;
    }
    if (n.IsNull()) return nullptr;
    // Plain scalars that read as numbers become numbers (GeoJSON coordinates).
    const std::string s = n.Scalar();
    if (n.Tag() != "!") {
      double v = 0;
      const char* begin = s.data() + (s.size() > 0 && s[0] == '+' ? 1 : 0);
      const auto [end, ec] = std::from_chars(begin, s.data() + s.size(), v);
      if (!s.empty() && ec == std::errc() && end == s.data() + s.size()) return v;
    }
    CheckUtf8(n, key, s);
    return s;
  }

  SafeSetSource SafeSet(const YAML::Node& n) const {
    if (n.IsScalar()) {
      SafeSetSource s = SafeSetSource::Guess(String(n, "safe_set"));
      if (s.kind == SafeSetSource::Kind::kFile) s.text = Path(n, "safe_set");
      if (s.text.empty()) Fail(n, "safe_set", "empty");
      return s;
    }
    const auto entries = Entries(n, "safe_set", {"file", "wkt", "geojson", "scenario"});
    if (entries.size() != 1) Fail(n, "safe_set", "give exactly one of file, wkt, geojson, scenario");
    const auto& [kind, value] = entries[0];
    SafeSetSource s;
    if (kind == "file") {
      s.kind = SafeSetSource::Kind::kFile;
      s.text = Path(value, "safe_set.file");
    } else if (kind == "wkt") {
      s.kind = SafeSetSource::Kind::kWkt;
      s.text = String(value, "safe_set.wkt");
    } else if (kind == "geojson") {
      s.kind = SafeSetSource::Kind::kGeoJson;
      s.text = value.IsScalar() ? String(value, "safe_set.geojson") : ToJson(value, "safe_set.geojson").dump();
    } else {
      s.kind = SafeSetSource::Kind::kScenario;
      s.text = String(value, "safe_set.scenario");
      if (s.text != "corridor")
        Fail(value, "safe_set.scenario", "unknown scenario \"" + s.text + "\" (known: corridor)");
    }
    return s;
  }

  PropertySpec Read(const YAML::Node& root) const {
    PropertySpec p;
    if (root.IsNull()) Fail(root, "", "empty property file");
    static const std::set<std::string> kKeys = {
        "name",   "description", "safe_set",  "normalization", "center_point",     "center",
        "radius", "lambda",      "max_speed", "robot_radius",  "method",           "tolerance",
        "data",   "units",       "goals",     "gates",         "goal_speed_bound", "sphere_world"};
    for (const auto& [key, v] : Entries(root, "", kKeys)) {
      if (key == "name")
        p.name = String(v, key);
      else if (key == "description")
        p.description = String(v, key);
      else if (key == "safe_set")
        p.safe_set = SafeSet(v);
      else if (key == "normalization") {
        for (const auto& [k, w] : Entries(v, key, {"scale", "offset"})) {
          const std::vector<double> list = Numbers(w, key + "." + k);
          if (k == "scale") {
            for (double s : list)
              if (s == 0) Fail(w, key + ".scale", "must be non-zero");
            p.input_scale = list;
          } else {
            p.input_offset = list;
          }
        }
      } else if (key == "center_point")
        p.center_point = Point(v, key);
      else if (key == "center")
        p.center = Point(v, key);
      else if (key == "radius") {
        if (v.IsScalar() && v.Scalar() == "max") {
          p.radius_max = true;
        } else {
          const double r = Number(v, key);
          if (!(r >= 0)) Fail(v, key, "must be >= 0 or max");
          p.radius = r + 0.0;  // -0 is 0
        }
      } else if (key == "lambda") {
        p.lambda = Number(v, key);
        if (!(*p.lambda > 0)) Fail(v, key, "must be > 0");
      } else if (key == "max_speed") {
        p.max_speed = Number(v, key);
        if (!(*p.max_speed > 0 && std::isfinite(*p.max_speed))) Fail(v, key, "must be a finite number > 0");
      } else if (key == "robot_radius") {
        p.robot_radius = Number(v, key);
        if (!(*p.robot_radius >= 0 && std::isfinite(*p.robot_radius))) Fail(v, key, "must be a finite number >= 0");
      } else if (key == "goal_speed_bound") {
        p.goal_speed_bound = Number(v, key);
        if (!(*p.goal_speed_bound > 0)) Fail(v, key, "must be > 0");
      } else if (key == "method") {
        p.method = String(v, key);
        if (!verify::ClearanceMethodFromFlag(*p.method)) {
          std::string known;
          for (const std::string& name : verify::ClearanceMethodFlagNames())
            known += (known.empty() ? "" : ", ") + name;
          Fail(v, key, "unknown method \"" + *p.method + "\" (known: " + known + ")");
        }
      } else if (key == "tolerance") {
        p.tolerance = Number(v, key);
        if (!(*p.tolerance > 0 && *p.tolerance < 1)) Fail(v, key, "must be in (0, 1)");
      } else if (key == "data")
        p.data = Path(v, key);
      else if (key == "units")
        p.world_unit = String(v, key);
      else if (key == "sphere_world") {
        const std::string where = source_ + ":" + std::to_string(v.Mark().line + 1);
        if (v.IsMap()) {
          SphereWorldSpec s;
          s.kind = SphereWorldSpec::Kind::kDisks;
          s.world = ParseSphereWorldJson(ToJson(v, key).dump(), where);
          s.source = where + " (sphere_world)";
          p.sphere_world = s;
        } else {
          const std::string text = String(v, key);
          p.sphere_world = SphereWorldSpecFromText(text == "auto" || text == "none" ? text : Path(v, key), where);
          if (text == "auto" || text == "none") p.sphere_world->source = where + " (sphere_world: " + text + ")";
        }
      } else if (key == "goals") {
        if (!v.IsSequence()) Fail(v, key, "expected a list of points [[x, y], ...]");
        for (std::size_t i = 0; i < v.size(); ++i) p.goals.push_back(Point(v[i], key + "[" + std::to_string(i) + "]"));
      } else if (key == "gates") {
        for (const auto& [k, w] : Entries(v, key, {"min_coverage", "max_velocity", "max_kappa", "min_sigma"})) {
          const double x = Number(w, key + "." + k);
          if (k == "min_coverage") {
            if (!(x >= 0 && x <= 1)) Fail(w, key + "." + k, "must be in [0, 1] (a share, not a percentage)");
            p.gates.min_coverage = x;
          } else {
            if (!(x > 0)) Fail(w, key + "." + k, "must be > 0");
            (k == "max_velocity" ? p.gates.max_velocity : k == "max_kappa" ? p.gates.max_kappa : p.gates.min_sigma) = x;
          }
        }
      }
    }
    if (p.center && p.center_point) Fail(root["center"], "center", "give center_point or center, not both");
    return p;
  }

 private:
  std::string source_, base_dir_;
  std::size_t value_budget_;
  mutable std::size_t values_ = 0;
};

}  // namespace

SafeSetSource SafeSetSource::Guess(const std::string& text) {
  SafeSetSource s;
  s.text = text;
  const std::string t = TrimLeft(text);
  // WKT: SRID=...; or a (MULTI)POLYGON keyword followed by '(', Z, M or EMPTY
  // (so a file named "polygons.wkt" stays a path).
  std::size_t n = 0;
  while (n < t.size() && std::isalpha(static_cast<unsigned char>(t[n]))) ++n;
  const std::string word = Upper(t.substr(0, n));
  const std::string rest = Upper(TrimLeft(t.substr(n)));
  const bool wkt =
      Upper(t.substr(0, 5)) == "SRID=" ||
      ((word == "POLYGON" || word == "MULTIPOLYGON") &&
       (rest.rfind("(", 0) == 0 || rest.rfind("Z", 0) == 0 || rest.rfind("M", 0) == 0 || rest.rfind("EMPTY", 0) == 0));
  if (text == "corridor" || text == "scenario:corridor") {
    s.kind = Kind::kScenario;
    s.text = "corridor";
  } else if (!t.empty() && t[0] == '{') {
    s.kind = Kind::kGeoJson;
  } else if (wkt) {
    s.kind = Kind::kWkt;
  } else {
    s.kind = Kind::kFile;
  }
  return s;
}

std::string SafeSetSource::Describe(const std::string& property_file) const {
  const std::string in = property_file.empty() ? "" : " in " + property_file;
  switch (kind) {
    case Kind::kFile:
      return text;
    case Kind::kScenario:
      return "scenario:" + text;
    case Kind::kWkt:
      return "inline WKT" + in;
    case Kind::kGeoJson:
      return "inline GeoJSON" + in;
  }
  return text;
}

SphereWorldSpec SphereWorldSpecFromText(const std::string& text, const std::string& source) {
  SphereWorldSpec s;
  s.source = source;
  if (text == "none") return s;
  if (text == "auto") {
    s.kind = SphereWorldSpec::Kind::kAuto;
    return s;
  }
  s.kind = SphereWorldSpec::Kind::kDisks;
  s.world = ParseSphereWorldJson(ReadFileToString(text), text);
  s.source = text;
  return s;
}

PropertySpec PropertySpec::MergedWith(const PropertySpec& o) const {
  PropertySpec m = *this;
  if (o.sphere_world) m.sphere_world = o.sphere_world;
  if (!o.name.empty()) m.name = o.name;
  if (!o.description.empty()) m.description = o.description;
  if (o.safe_set) m.safe_set = o.safe_set;
  if (o.input_scale) m.input_scale = o.input_scale;
  if (o.input_offset) m.input_offset = o.input_offset;
  if (o.center_point || o.center) {
    m.center_point = o.center_point;
    m.center = o.center;
  }
  if (o.radius_max || o.radius) {
    m.radius_max = o.radius_max;
    m.radius = o.radius;
  }
  if (o.lambda) m.lambda = o.lambda;
  if (o.max_speed) m.max_speed = o.max_speed;
  if (o.robot_radius) m.robot_radius = o.robot_radius;
  if (o.lambda && !o.max_speed) m.max_speed.reset();  // a rate given on top of the file's speed
  if (o.max_speed && !o.lambda) m.lambda.reset();
  if (o.goal_speed_bound) m.goal_speed_bound = o.goal_speed_bound;
  if (o.method) m.method = o.method;
  if (o.tolerance) m.tolerance = o.tolerance;
  if (o.data) m.data = o.data;
  if (o.world_unit) m.world_unit = o.world_unit;
  if (!o.goals.empty()) m.goals = o.goals;
  if (o.gates.min_coverage) m.gates.min_coverage = o.gates.min_coverage;
  if (o.gates.max_velocity) m.gates.max_velocity = o.gates.max_velocity;
  if (o.gates.max_kappa) m.gates.max_kappa = o.gates.max_kappa;
  if (o.gates.min_sigma) m.gates.min_sigma = o.gates.min_sigma;
  return m;
}

PropertySpec ParsePropertySpec(const std::string& text, const std::string& source, const std::string& base_dir) {
  std::vector<YAML::Node> documents;
  try {
    documents = YAML::LoadAll(text);
  } catch (const YAML::Exception& e) {
    ThrowDataError(source + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML/JSON (" + e.msg + ")");
  }
  if (documents.empty()) ThrowDataError(source + ": empty property file");
  // One property per file: a later document would be silently ignored.
  if (documents.size() > 1) {
    const int line = documents[1].Mark().line;
    ThrowDataError(source + (line >= 0 ? ":" + std::to_string(line + 1) : "") + ": a second YAML document (" +
                   std::to_string(documents.size()) + " in all); a property file holds one");
  }
  try {
    return Reader(source, base_dir, text.size()).Read(documents.front());
  } catch (const YAML::Exception& e) {  // a conversion the reader did not anticipate
    ThrowDataError(source + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

PropertyFile ReadPropertyFile(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext != ".yaml" && ext != ".yml" && ext != ".json")
    ThrowUsageError("--property: " + path + ": expected a .yaml, .yml or .json file");
  PropertyFile f;
  f.path = path;
  const std::string text = ReadFileToString(path);
  f.sha256 = Sha256Hex(text);
  // A .json file is strict JSON: YAML would take `{...} garbage` or a later document.
  if (ext == ".json") {
    try {
      const nlohmann::json strict = nlohmann::json::parse(text);
      (void)strict;
    } catch (const nlohmann::json::parse_error& e) {
      ThrowDataError(path + ": not valid JSON at byte " + std::to_string(e.byte) + " (" +
                     std::string(e.what()).substr(std::string(e.what()).find(':') + 2) + ")");
    }
  }
  f.spec = ParsePropertySpec(text, path, std::filesystem::path(path).parent_path().string());
  return f;
}

}  // namespace diffeocert::api
