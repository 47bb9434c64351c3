#include <diffeocert/reports/junit_report.h>

#include <cctype>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include <diffeocert/reports/report_util.h>

namespace diffeocert::reports {

namespace {

using internal::EscapeXml;
using internal::Find;
using internal::FindPath;
using internal::FormatNumber;
using internal::FormatValue;
using internal::NumberAt;
using internal::PointOf;
using internal::StringAt;

std::string Attr(const std::string& s) {
  std::string flat = s;
  for (char& ch : flat)
    if (ch == '\n' || ch == '\r' || ch == '\t') ch = ' ';
  return EscapeXml(flat);
}

std::string Time(double seconds) {
  if (!(seconds >= 0) || seconds > 1e12) seconds = 0;
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.6f", seconds);
  return buf;
}

std::string PointText(const std::array<double, 2>& p) {
  return "(" + FormatNumber(p[0]) + ", " + FormatNumber(p[1]) + ")";
}

// The radius as given (r) and how it is rounded for display (report_util.h).
struct RadiusShown {
  std::optional<double> r;
  const nlohmann::json* certificate = nullptr;
  std::string Text() const { return internal::FormatRadius(*certificate, *r, 0); }
};

// "statement; bounds [lo, hi]; r = ...; witness x_world=(..) value=..; detail".
// Bounds with every digit, each on its safe side (lower down, upper up).
std::string Summary(const std::string& name, const nlohmann::json& p, const RadiusShown& radius) {
  std::string s = StringAt(p, "statement").value_or(name);
  const auto lo = NumberAt(p, "lower_bound");
  const auto hi = NumberAt(p, "upper_bound");
  if (lo || hi)
    s += "; bounds [" + (lo ? internal::FormatLowerExact(*lo) : std::string("?")) + ", " +
         (hi ? internal::FormatUpperExact(*hi) : std::string("?")) + "]";
  if (const auto* v = Find(p, "value")) s += "; value " + FormatValue(*v);
  if (name == "boundary_clearance" && radius.r) s += "; r = " + radius.Text();
  if (const auto* w = Find(p, "witness")) {
    s += "; witness";
    if (const auto at = PointOf(Find(*w, "x_world"))) s += " x_world=" + PointText(*at);
    if (const auto v = NumberAt(*w, "value")) s += " value=" + FormatNumber(*v);
    if (!PointOf(Find(*w, "x_world")) && !NumberAt(*w, "value")) s += " " + internal::DumpJson(*w);
  }
  if (const auto d = StringAt(p, "detail")) s += "; " + *d;
  return s;
}

std::string Body(const std::string& name, const nlohmann::json& p, const RadiusShown& radius) {
  std::ostringstream b;
  b << "status: " << internal::StatusOf(p) << "\n";
  if (const auto s = StringAt(p, "statement")) b << "statement: " << *s << "\n";
  if (const auto lo = NumberAt(p, "lower_bound")) b << "lower_bound: " << internal::FormatLowerExact(*lo) << "\n";
  if (const auto hi = NumberAt(p, "upper_bound")) b << "upper_bound: " << internal::FormatUpperExact(*hi) << "\n";
  if (const auto* v = Find(p, "value")) b << "value: " << FormatValue(*v) << "\n";
  if (name == "boundary_clearance" && radius.r) b << "radius: " << radius.Text() << "\n";
  if (const auto* w = Find(p, "witness")) b << "witness: " << internal::DumpJson(*w) << "\n";
  b << "property: " << internal::DumpJson(p, 1) << "\n";
  return EscapeXml(b.str());
}

const nlohmann::json* FindPathOr(const nlohmann::json& c, std::initializer_list<const char*> keys) {
  static const nlohmann::json empty = nlohmann::json::object();
  const nlohmann::json* v = FindPath(c, keys);
  return v ? v : &empty;
}

// A name for class names: the path without its extension and leading ./ ../,
// anything but [A-Za-z0-9_-] as '_' ("models/corridor.safetensors" -> "models_corridor").
// An absolute path is taken relative to the working directory when inside it,
// else by its file name: the names stay the same on every machine and checkout.
std::string ModelId(const std::string& path) {
  std::string p = path;
  if (!p.empty() && p[0] == '/') {
    std::error_code ec;
    const std::filesystem::path cwd = std::filesystem::current_path(ec);
    const std::filesystem::path rel =
        ec ? std::filesystem::path() : std::filesystem::path(p).lexically_normal().lexically_relative(cwd);
    const std::string r = rel.generic_string();
    p = !r.empty() && r != "." && r.rfind("..", 0) != 0 ? r : std::filesystem::path(p).filename().string();
  }
  while (p.rfind("./", 0) == 0 || p.rfind("../", 0) == 0) p = p.substr(p[1] == '/' ? 2 : 3);
  const std::size_t slash = p.find_last_of('/');
  const std::size_t dot = p.find('.', slash == std::string::npos ? 0 : slash + 1);
  if (dot != std::string::npos && dot > (slash == std::string::npos ? 0 : slash + 1)) p = p.substr(0, dot);
  for (char& ch : p)
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '_' && ch != '-') ch = '_';
  return p.empty() ? "model" : p;
}

}  // namespace

std::string RenderJunit(const nlohmann::json& c) {
  internal::ValidateCertificate(c);
  const std::string verdict = *StringAt(c, "verdict");
  const RadiusShown radius{NumberAt(c, "radius"), &c};
  const nlohmann::json& properties = internal::Properties(c);

  // Several models gated in one pipeline must not collide: the suite and the
  // class names carry the model (and the property file's name when given).
  const std::string model_path = StringAt(*FindPathOr(c, {"model"}), "path").value_or("");
  const std::string model_id = ModelId(model_path);
  const std::string property_name = StringAt(c, "property_name").value_or("");
  std::string suite = "diffeocert " + (model_path.empty() ? std::string("(model not named)") : model_path);
  if (!property_name.empty()) suite += " [" + property_name + "]";
  const std::string class_prefix =
      "diffeocert." + model_id + (property_name.empty() ? "" : "." + ModelId(property_name));

  // Every property a certificate normally has appears, run or not.
  nlohmann::json all = properties;
  for (const char* expected : {"boundary_clearance", "center_preimage", "coverage", "lipschitz", "velocity",
                               "stability", "barrier", "gradient_flow"})
    if (!all.contains(expected))
      all[expected] = {{"status", "skipped"}, {"statement", expected}, {"detail", "not in this certificate"}};

  int tests = 0, failures = 0, errors = 0, skipped = 0;
  double total = 0;
  bool any_violated = false, any_not_passing = false;
  std::ostringstream cases;
  // S9 holds two statements: the planner's natural gradient flow (proved,
  // part of the verdict) and the plain gradient flow (a comparison outside
  // it, usually found to leave X'). One "certified" row for both read as if
  // the plain flow were safe; each gets its own testcase, and the comparison
  // passes whatever it finds, since it is not a claim about the planner.
  std::vector<std::pair<std::string, nlohmann::json>> entries;
  for (const auto& [name, p] : all.items()) {
    const nlohmann::json* natural = name == "gradient_flow" ? Find(p, "natural_gradient") : nullptr;
    const nlohmann::json* plain = name == "gradient_flow" ? Find(p, "gradient") : nullptr;
    if (!natural || !plain || !natural->is_object() || !plain->is_object()) {
      entries.emplace_back(name, p);
      continue;
    }
    nlohmann::json n = *natural;
    n["statement"] =
        "S9, the planner's flow: X' is forward invariant under the natural gradient flow G(x) xdot = lambda (z* - "
        "g(x)) for every goal in X'";
    if (const auto t = NumberAt(p, "seconds")) n["seconds"] = *t;
    entries.emplace_back(name + ".natural_gradient", n);
    nlohmann::json g = *plain;
    g["statement"] =
        "S9, a comparison outside the verdict (not the planner's flow): is X' forward invariant under the plain "
        "gradient flow xdot = -lambda grad_x (1/2)|g(x) - g(x*)|^2?";
    g["comparison_status"] = internal::StatusOf(*plain);
    g["status"] = "measured";
    g.erase("seconds");
    entries.emplace_back(name + ".gradient", g);
  }
  for (const auto& [name, p] : entries) {
    const std::string classname = class_prefix + "." + name;
    const std::string status = internal::StatusOf(p);
    const double seconds = NumberAt(p, "seconds").value_or(0);
    if (seconds >= 0 && seconds < 1e12) total += seconds;
    ++tests;
    cases << "    <testcase name=\"" << Attr(name) << "\" classname=\"" << Attr(classname) << "\" time=\""
          << Time(seconds) << "\">\n";
    const std::string summary = Summary(name, p, radius);
    if (status == "skipped") {
      ++skipped;
      cases << "      <skipped message=\"" << Attr("not run: " + StringAt(p, "detail").value_or(summary)) << "\"/>\n";
    } else if (status == "certified" || status == "measured") {
      cases << "      <system-out>" << Body(name, p, radius) << "</system-out>\n";
    } else if (status == "violated") {
      ++failures;
      any_violated = any_not_passing = true;
      cases << "      <failure type=\"violated\" message=\"" << Attr("violated: " + summary) << "\">"
            << Body(name, p, radius) << "</failure>\n";
    } else {
      ++errors;
      any_not_passing = true;
      const std::string what = status == "inconclusive" ? "inconclusive" : "unknown status \"" + status + "\"";
      cases << "      <error type=\"" << Attr(status == "inconclusive" ? "inconclusive" : "unknown-status")
            << "\" message=\"" << Attr(what + ": " + summary) << "\">" << Body(name, p, radius) << "</error>\n";
    }
    cases << "    </testcase>\n";
  }
  // Guard: the report must not pass when the verdict does not.
  const std::string explanation = StringAt(c, "explanation").value_or("");
  if ((verdict == "violated" && !any_violated) || (verdict == "inconclusive" && !any_not_passing)) {
    ++tests;
    const bool violated = verdict == "violated";
    (violated ? failures : errors)++;
    const char* tag = violated ? "failure" : "error";
    cases << "    <testcase name=\"verdict\" classname=\"" << Attr(class_prefix + ".verdict")
          << "\" time=\"0.000000\">\n"
          << "      <" << tag << " type=\"" << verdict << "\" message=\"" << Attr(verdict + ": " + explanation) << "\">"
          << EscapeXml("verdict: " + verdict + "\nexplanation: " + explanation + "\n") << "</" << tag
          << ">\n    </testcase>\n";
  }

  std::ostringstream o;
  const std::string counts = "tests=\"" + std::to_string(tests) + "\" failures=\"" + std::to_string(failures) +
                             "\" errors=\"" + std::to_string(errors) + "\" skipped=\"" + std::to_string(skipped) +
                             "\" time=\"" + Time(total) + "\"";
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  o << "<testsuites name=\"" << Attr(suite) << "\" " << counts << ">\n";
  o << "  <testsuite name=\"" << Attr(suite) << "\" " << counts << ">\n";
  o << "    <properties>\n";
  auto property = [&](const std::string& key, const nlohmann::json* v) {
    if (v) o << "      <property name=\"" << Attr(key) << "\" value=\"" << Attr(FormatValue(*v)) << "\"/>\n";
  };
  property("verdict", Find(c, "verdict"));
  property("explanation", Find(c, "explanation"));
  property("radius", Find(c, "radius"));
  property("radius_mode", Find(c, "radius_mode"));
  property("model.path", FindPath(c, {"model", "path"}));
  property("model.sha256", FindPath(c, {"model", "sha256"}));
  property("safe_set.source", FindPath(c, {"safe_set", "source"}));
  property("safe_set.sha256", FindPath(c, {"safe_set", "sha256"}));
  property("property_file.path", FindPath(c, {"property_file", "path"}));
  property("property_file.sha256", FindPath(c, {"property_file", "sha256"}));
  property("safety_verdict", Find(c, "safety_verdict"));
  property("tool.version", FindPath(c, {"tool", "version"}));
  property("schema", Find(c, "schema"));
  o << "    </properties>\n";
  o << cases.str();
  o << "  </testsuite>\n</testsuites>\n";
  return o.str();
}

}  // namespace diffeocert::reports
