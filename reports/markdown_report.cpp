#include <diffeocert/reports/markdown_report.h>

#include <algorithm>
#include <cctype>
#include <sstream>

#include <diffeocert/reports/coverage_advice.h>
#include <diffeocert/reports/report_text.h>
#include <diffeocert/reports/report_util.h>

namespace diffeocert::reports {

namespace {

using internal::Find;
using internal::FindPath;
using internal::FormatNumber;
using internal::FormatValue;
using internal::NumberAt;
using internal::PointOf;
using internal::StringAt;

std::string E(const std::string& s) { return EscapeMarkdown(s); }

// Hex digests go in code spans; anything else is escaped text.
std::string Hash(const nlohmann::json* v) {
  if (!v || !v->is_string()) return "";
  const std::string s = v->get<std::string>();
  if (s.empty()) return "(none)";
  const bool hex = std::all_of(s.begin(), s.end(), [](unsigned char ch) { return std::isxdigit(ch); });
  return hex ? "`" + s + "`" : E(s);
}

std::string Text(const nlohmann::json* v) { return v ? E(FormatValue(*v)) : ""; }

}  // namespace

std::string EscapeMarkdown(const std::string& raw) {
  const std::string s = internal::SanitizeUtf8(raw);
  static const std::string kSpecial = "\\`*_[]<>|&~$";  // enough once [ ] cannot open a link
  std::string out;
  out.reserve(s.size() + 8);
  for (char ch : s) {
    if (ch == '\n' || ch == '\r' || ch == '\t') {
      out += ' ';
    } else {
      if (kSpecial.find(ch) != std::string::npos) out += '\\';
      out += ch;
    }
  }
  return out;
}

std::string RenderMarkdown(const nlohmann::json& c) {
  internal::ValidateCertificate(c);
  const std::string upper = internal::VerdictHeading(c);
  const nlohmann::json& properties = internal::Properties(c);
  const std::string model_path = FindPath(c, {"model", "path"}) && FindPath(c, {"model", "path"})->is_string()
                                     ? FindPath(c, {"model", "path"})->get<std::string>()
                                     : internal::ModelName(c);

  std::ostringstream o;
  o << "## diffeocert: " << upper << " for " << E(model_path) << "\n\n";
  if (const auto n = StringAt(c, "property_name")) o << "Property **" << E(*n) << "**";
  const std::string set = internal::SafeSetWords(c);
  if (!set.empty()) o << (StringAt(c, "property_name") ? ", safe set: " : "Safe set: ") << E(set);
  if (StringAt(c, "property_name") || !set.empty()) o << ".\n\n";
  o << E(internal::Headline(c)) << "\n\n";
  if (const auto cov = AdviseCoverage(c)) o << (cov->low ? "**Low coverage:** " : "") << E(cov->text) << ".\n\n";

  const auto facts = internal::KeyFacts(c);
  if (!facts.empty()) {
    o << "| Key number | Value | |\n| --- | --- | --- |\n";
    for (const auto& f : facts) o << "| " << E(f.label) << " | " << E(f.readable) << " | " << E(f.note) << " |\n";
    o << "\n";
  }
  if (const std::string next = internal::NextStep(c); !next.empty()) o << "**Next step:** " << E(next) << "\n\n";

  if (properties.empty()) {
    o << "No properties in this certificate.\n\n";
  } else {
    o << "| Property | Status | Result | Method | Time |\n";
    o << "| --- | --- | --- | --- | --- |\n";
    for (const internal::PropertyRow& row : internal::PropertyRows(c))
      o << "| " << E(row.name) << " | " << E(row.status) << " | " << E(row.result) << " | " << E(row.method) << " | "
        << (row.seconds ? internal::FormatSeconds(*row.seconds) : "") << " |\n";
    o << "\n";
    for (const auto& [name, p] : properties.items()) {
      const auto* w = Find(p, "witness");
      if (!w) continue;
      o << "**Witness** (" << E(name) << "):";
      const auto at = PointOf(Find(*w, "x_world"));
      if (at) o << " x = (" << FormatNumber((*at)[0]) << ", " << FormatNumber((*at)[1]) << ") in world coordinates";
      if (const auto v = NumberAt(*w, "value")) o << (at ? "," : "") << " value " << FormatNumber(*v);
      if (!at && !NumberAt(*w, "value")) o << " " << E(internal::DumpJson(*w));
      o << ".\n\n";
    }
    for (const auto& [name, p] : properties.items()) {
      const std::string status = internal::StatusOf(p);
      const auto d = StringAt(p, "detail");
      if (d && (status == "violated" || status == "inconclusive")) o << "**" << E(name) << "**: " << E(*d) << ".\n\n";
    }
  }

  o << "<details><summary>Inputs</summary>\n\n| Input | Value |\n| --- | --- |\n";
  o << "| Model | " << Text(FindPath(c, {"model", "path"})) << " |\n";
  o << "| Model sha256 | " << Hash(FindPath(c, {"model", "sha256"})) << " |\n";
  if (const auto* k = FindPath(c, {"model", "architecture", "kind"})) o << "| Architecture | " << Text(k) << " |\n";
  o << "| Safe set | " << Text(FindPath(c, {"safe_set", "source"})) << " |\n";
  o << "| Safe set sha256 | " << Hash(FindPath(c, {"safe_set", "sha256"})) << " |\n";
  if (const auto* a = FindPath(c, {"safe_set", "area"})) o << "| Safe set area | " << Text(a) << " |\n";
  if (const auto* pf = FindPath(c, {"property_file", "path"})) o << "| Property file | " << Text(pf) << " |\n";
  if (const auto* ph = FindPath(c, {"property_file", "sha256"})) o << "| Property file sha256 | " << Hash(ph) << " |\n";
  o << "| Tool | " << Text(FindPath(c, {"tool", "name"})) << " " << Text(FindPath(c, {"tool", "version"})) << " ("
    << E(*StringAt(c, "schema")) << ") |\n\n</details>\n";
  return o.str();
}

}  // namespace diffeocert::reports
