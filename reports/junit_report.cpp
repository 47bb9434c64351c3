#include "reports/junit_report.h"

#include <cstdio>
#include <sstream>

#include "reports/report_util.h"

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

// "statement; bounds [lo, hi]; r = ...; witness x_world=(..) value=..; detail".
std::string Summary(const std::string& name, const nlohmann::json& p, std::optional<double> radius) {
  std::string s = StringAt(p, "statement").value_or(name);
  const auto lo = NumberAt(p, "lower_bound");
  const auto hi = NumberAt(p, "upper_bound");
  if (lo || hi)
    s += "; bounds [" + (lo ? FormatNumber(*lo) : std::string("?")) + ", " +
         (hi ? FormatNumber(*hi) : std::string("?")) + "]";
  if (const auto* v = Find(p, "value")) s += "; value " + FormatValue(*v);
  if (name == "boundary_clearance" && radius) s += "; r = " + FormatNumber(*radius);
  if (const auto* w = Find(p, "witness")) {
    s += "; witness";
    if (const auto at = PointOf(Find(*w, "x_world"))) s += " x_world=" + PointText(*at);
    if (const auto v = NumberAt(*w, "value")) s += " value=" + FormatNumber(*v);
    if (!PointOf(Find(*w, "x_world")) && !NumberAt(*w, "value")) s += " " + internal::DumpJson(*w);
  }
  if (const auto d = StringAt(p, "detail")) s += "; " + *d;
  return s;
}

std::string Body(const std::string& name, const nlohmann::json& p, std::optional<double> radius) {
  std::ostringstream b;
  b << "status: " << internal::StatusOf(p) << "\n";
  if (const auto s = StringAt(p, "statement")) b << "statement: " << *s << "\n";
  if (const auto lo = NumberAt(p, "lower_bound")) b << "lower_bound: " << FormatNumber(*lo) << "\n";
  if (const auto hi = NumberAt(p, "upper_bound")) b << "upper_bound: " << FormatNumber(*hi) << "\n";
  if (const auto* v = Find(p, "value")) b << "value: " << FormatValue(*v) << "\n";
  if (name == "boundary_clearance" && radius) b << "radius: " << FormatNumber(*radius) << "\n";
  if (const auto* w = Find(p, "witness")) b << "witness: " << internal::DumpJson(*w) << "\n";
  b << "property: " << internal::DumpJson(p, 1) << "\n";
  return EscapeXml(b.str());
}

}  // namespace

std::string RenderJunit(const nlohmann::json& c) {
  internal::ValidateCertificate(c);
  const std::string verdict = *StringAt(c, "verdict");
  const auto radius = NumberAt(c, "radius");
  const nlohmann::json& properties = internal::Properties(c);

  int tests = 0, failures = 0, errors = 0;
  double total = 0;
  bool any_violated = false, any_not_passing = false;
  std::ostringstream cases;
  for (const auto& [name, p] : properties.items()) {
    const std::string status = internal::StatusOf(p);
    const double seconds = NumberAt(p, "seconds").value_or(0);
    if (seconds >= 0 && seconds < 1e12) total += seconds;
    ++tests;
    cases << "    <testcase name=\"" << Attr(name) << "\" classname=\"diffeocert." << Attr(name) << "\" time=\""
          << Time(seconds) << "\">\n";
    const std::string summary = Summary(name, p, radius);
    if (status == "certified" || status == "measured") {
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
    cases << "    <testcase name=\"verdict\" classname=\"diffeocert.verdict\" time=\"0.000000\">\n"
          << "      <" << tag << " type=\"" << verdict << "\" message=\"" << Attr(verdict + ": " + explanation)
          << "\">" << EscapeXml("verdict: " + verdict + "\nexplanation: " + explanation + "\n") << "</" << tag
          << ">\n    </testcase>\n";
  }

  std::ostringstream o;
  const std::string counts = "tests=\"" + std::to_string(tests) + "\" failures=\"" + std::to_string(failures) +
                             "\" errors=\"" + std::to_string(errors) + "\" skipped=\"0\" time=\"" + Time(total) +
                             "\"";
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  o << "<testsuites name=\"diffeocert\" " << counts << ">\n";
  o << "  <testsuite name=\"diffeocert\" " << counts << ">\n";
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
  property("tool.version", FindPath(c, {"tool", "version"}));
  property("schema", Find(c, "schema"));
  o << "    </properties>\n";
  o << cases.str();
  o << "  </testsuite>\n</testsuites>\n";
  return o.str();
}

}  // namespace diffeocert::reports
