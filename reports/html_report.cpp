#include <diffeocert/reports/html_report.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>

#include <diffeocert/reports/coverage_advice.h>
#include <diffeocert/reports/figures.h>
#include <diffeocert/reports/report_text.h>
#include <diffeocert/reports/report_util.h>
#include <diffeocert/src/error.h>

namespace diffeocert::reports {

namespace {

using diffeocert::Rounding;
using internal::EscapeXml;
using internal::Find;
using internal::FindPath;
using internal::FormatNumber;
using internal::FormatValue;
using internal::NumberAt;
using internal::Point;
using internal::PointOf;
using internal::StringAt;

std::string H(const std::string& s) { return EscapeXml(s); }

std::string StatusClass(const std::string& status) {
  return internal::IsKnownStatus(status) ? "status-" + status : "status-unknown";
}

const char* kStyle = R"CSS(
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,Helvetica,Arial,sans-serif;margin:0;color:#1f2328;background:#fff;line-height:1.45}
main{max-width:1100px;margin:0 auto;padding:0 1.2rem 2rem}
h1{font-size:1.35rem;margin:1.2rem 0 .2rem}h1 .model{font-family:ui-monospace,SFMono-Regular,Menlo,Consolas,monospace}
.subtitle{color:#57606a;margin:0 0 .6rem}
h2{font-size:1.15rem;margin:1.6rem 0 .5rem;border-bottom:1px solid #d0d7de;padding-bottom:.2rem}
h3{font-size:1rem;margin:1.1rem 0 .4rem}
.banner{padding:1rem 1.2rem;border-radius:8px;border:2px solid;margin:1rem 0}
.banner .verdict{font-size:1.7rem;font-weight:700;letter-spacing:.05em}
.banner p{margin:.35rem 0}.banner .headline{font-size:1.05rem}
.banner .explanation{font-size:.85rem;opacity:.85}
.facts{display:flex;flex-wrap:wrap;gap:.6rem;margin:.7rem 0 .2rem;padding:0;list-style:none}
.facts li{background:rgba(255,255,255,.7);border:1px solid rgba(0,0,0,.12);border-radius:6px;padding:.35rem .6rem;min-width:11rem}
.facts .label{display:block;font-size:.78rem;opacity:.8}.facts .value{font-weight:600;white-space:nowrap}
.facts .note{display:block;font-size:.75rem;font-style:italic;opacity:.75}
.verdict-certified{background:#dafbe1;border-color:#1a7f37;color:#0f5323}
.verdict-violated{background:#ffebe9;border-color:#cf222e;color:#82071e}
.verdict-inconclusive{background:#fff8c5;border-color:#bf8700;color:#6c4400}
.next-step{border-left:4px solid #bf8700;background:#fff8c5;padding:.5rem .8rem;margin:.8rem 0}
.table-wrap{overflow-x:auto}
table{border-collapse:collapse;width:100%;font-size:.92rem}
th,td{border:1px solid #d0d7de;padding:.3rem .5rem;text-align:left;vertical-align:top;word-break:normal;overflow-wrap:normal;hyphens:none}
th{background:#f6f8fa}
table.kv{width:auto}table.kv th{font-weight:600;white-space:nowrap}
td.name,td.status-cell,td.time{white-space:nowrap}
td.statement{min-width:16rem}td.result{min-width:13rem}td.result .num{white-space:normal}
td.method{max-width:14rem}
.status{display:inline-block;padding:0 .45rem;border-radius:1rem;font-weight:600;font-size:.85rem;border:1px solid;white-space:nowrap}
.status-certified{background:#dafbe1;color:#0f5323;border-color:#1a7f37}
.status-violated{background:#ffebe9;color:#82071e;border-color:#cf222e}
.status-inconclusive{background:#fff8c5;color:#6c4400;border-color:#bf8700}
.status-measured{background:#ddf4ff;color:#0a3069;border-color:#218bff}
.status-skipped{background:#f6f8fa;color:#57606a;border-color:#8c959f}
.status-unknown{background:#eaeef2;color:#24292f;border-color:#6e7781}
.val{font-family:ui-monospace,SFMono-Regular,Menlo,Consolas,monospace;font-size:.88em}
code,.num{font-family:ui-monospace,SFMono-Regular,Menlo,Consolas,monospace;font-size:.88em;white-space:nowrap}
.hash{font-family:ui-monospace,SFMono-Regular,Menlo,Consolas,monospace;font-size:.85em;white-space:nowrap}
details{margin:.4rem 0}summary{cursor:pointer;font-weight:600}
pre{white-space:pre-wrap;overflow-wrap:anywhere;background:#f6f8fa;padding:.5rem;border-radius:4px;max-height:20rem;overflow:auto}
figure{margin:1.2rem 0}figcaption{font-size:.88rem;color:#57606a;margin-top:.3rem;max-width:52rem}
figure svg{max-width:100%;height:auto;border:1px solid #d0d7de;border-radius:4px}
.note{color:#57606a;font-style:italic}.warning{color:#82071e;font-weight:600}
@media print{.banner,.status{-webkit-print-color-adjust:exact;print-color-adjust:exact}}
)CSS";

// A JSON value as HTML: objects as key/value tables, arrays of objects as
// lists, scalars (and short scalar arrays) as text.
void ValueHtml(std::ostringstream& o, const nlohmann::json& v, int depth = 0) {
  if (v.is_object() && depth < 6) {
    if (v.empty()) {
      o << "<span class=\"note\">(empty)</span>";
      return;
    }
    o << "<table class=\"kv\">";
    for (const auto& [key, value] : v.items()) {
      o << "<tr><th>" << H(key) << "</th><td>";
      ValueHtml(o, value, depth + 1);
      o << "</td></tr>";
    }
    o << "</table>";
  } else if (v.is_array() && !v.empty() && depth < 6 &&
             std::any_of(v.begin(), v.end(), [](const nlohmann::json& e) { return e.is_structured(); })) {
    const std::size_t shown = std::min<std::size_t>(v.size(), 50);
    o << "<ol start=\"0\">";
    for (std::size_t k = 0; k < shown; ++k) {
      o << "<li>";
      ValueHtml(o, v[k], depth + 1);
      o << "</li>";
    }
    o << "</ol>";
    if (shown < v.size()) o << "<span class=\"note\">... " << v.size() - shown << " more</span>";
  } else {
    o << "<span class=\"val\">" << H(FormatValue(v)) << "</span>";
  }
}

// ------------------------------------------------------------ page

void InputsSection(std::ostringstream& o, const nlohmann::json& c) {
  o << "<h2>Inputs</h2><table class=\"kv inputs\">";
  auto row = [&](const std::string& key, const nlohmann::json* v, bool code = false) {
    if (!v) return;
    o << "<tr><th>" << H(key) << "</th><td>";
    if (code && v->is_string())
      o << "<code class=\"hash\">" << H(v->get<std::string>()) << "</code>";
    else
      ValueHtml(o, *v, 1);
    o << "</td></tr>";
  };
  row("model path", FindPath(c, {"model", "path"}), true);
  row("model sha256", FindPath(c, {"model", "sha256"}), true);
  row("architecture", FindPath(c, {"model", "architecture"}));
  if (const auto* m = Find(c, "model"))
    for (const auto& [k, v] : m->items())
      if (k != "path" && k != "sha256" && k != "architecture") row("model " + k, &v);
  row("safe set source", FindPath(c, {"safe_set", "source"}), true);
  row("safe set sha256", FindPath(c, {"safe_set", "sha256"}), true);
  row("safe set area", FindPath(c, {"safe_set", "area"}));
  if (const auto* s = Find(c, "safe_set")) {
    for (const auto& [k, v] : s->items()) {
      if (k == "source" || k == "sha256" || k == "area") continue;
      if (k == "wkt" && v.is_string()) {
        o << "<tr><th>safe set wkt</th><td><details><summary>" << v.get<std::string>().size()
          << " characters</summary><pre>" << H(v.get<std::string>()) << "</pre></details></td></tr>";
      } else {
        row("safe set " + k, &v);
      }
    }
  }
  row("property file", FindPath(c, {"property_file", "path"}), true);
  row("property file sha256", FindPath(c, {"property_file", "sha256"}), true);
  row("normalization", Find(c, "normalization"));
  row("world unit", Find(c, "world_unit"));
  row("planner rate lambda", Find(c, "lambda"));
  row("centre c (z-space)", Find(c, "center"));
  row("centre point x_c (world)", Find(c, "center_point"));
  row("tool", Find(c, "tool"));
  row("schema", Find(c, "schema"), true);
  static const std::set<std::string> kKnown = {"schema",      "verdict",       "explanation",  "radius",
                                               "radius_mode", "center",        "center_point", "model",
                                               "safe_set",    "normalization", "tool",         "properties",
                                               "figures",     "property_file", "world_unit",   "lambda"};
  for (const auto& [k, v] : c.items())
    if (!kKnown.count(k)) row(k, &v);
  o << "</table>\n";
}

// "(-0.3694, 4.06)|(-0.36936020282100124, 4.059911550...)": rounded for the cell, exact for its tooltip.
std::string Where(const Point& p) {
  return "(" + internal::FormatReadable(p[0]) + ", " + internal::FormatReadable(p[1]) + ")|(" + FormatNumber(p[0]) +
         ", " + FormatNumber(p[1]) + ")";
}

// The lead's certified constants, with every exact number visible.
void ConstantsSection(std::ostringstream& o, const nlohmann::json& c) {
  const nlohmann::json& props = internal::Properties(c);
  const std::string unit = internal::WorldUnit(c);
  struct Row {
    std::string quantity, bound, exact, where;
  };
  std::vector<Row> rows;
  auto bounds = [&](const std::string& quantity, const nlohmann::json* p, const std::string& u) {
    if (!p) return;
    const auto lo = NumberAt(*p, "lower_bound"), hi = NumberAt(*p, "upper_bound");
    if (!lo && !hi) return;
    Row r;
    r.quantity = quantity;
    r.bound = lo && hi ? "[" + internal::FormatLower(*lo) + ", " + internal::FormatUpper(*hi) + "]" + u
              : lo     ? ">= " + internal::FormatLower(*lo) + u
                       : "<= " + internal::FormatUpper(*hi) + u;
    r.exact = (lo ? "lower " + internal::FormatLowerExact(*lo) : std::string()) + (lo && hi ? ", " : "") +
              (hi ? "upper " + internal::FormatUpperExact(*hi) : std::string());
    if (const auto at = PointOf(FindPath(*p, {"witness", "x_world"}))) r.where = Where(*at);
    rows.push_back(r);
  };
  // One number: kUp for an upper bound ("<= "), kDown for a lower bound (">= "), kNearest for a parameter.
  auto single = [&](const std::string& quantity, const nlohmann::json* p, const char* key, Rounding rounding,
                    const std::string& u) {
    if (!p) return;
    const auto v = NumberAt(*p, key);
    if (!v) return;
    const std::string prefix = rounding == Rounding::kUp ? "<= " : rounding == Rounding::kDown ? ">= " : "";
    rows.push_back(
        {quantity, prefix + internal::FormatBound(*v, rounding) + u, internal::FormatBoundExact(*v, rounding), ""});
  };
  auto count = [&](const std::string& quantity, const nlohmann::json* p, const char* key) {
    if (!p) return;
    if (const auto v = NumberAt(*p, key)) rows.push_back({quantity, internal::FormatCount(*v), FormatNumber(*v), ""});
  };
  const auto* lip = Find(props, "lipschitz");
  if (lip) {
    bounds("sigma_min(G(x)) over X'", Find(*lip, "sigma_min"), "");
    bounds("sigma_max(G(x)) over X'", Find(*lip, "sigma_max"), "");
    bounds("sigma_max(G(x)) over the hull of the safe set, conv(X_safe)", Find(*lip, "sigma_max_hull"), "");
    single("structural mu_g (sigma_min everywhere)", lip, "structural_mu", Rounding::kDown, "");
    single("structural nu_g (sigma_max everywhere)", lip, "structural_nu", Rounding::kUp, "");
    count("linear regions of g over conv(X_safe)", lip, "regions");
    count("linear regions of g that meet X'", lip, "regions_x_prime");
  }
  const auto* vel = Find(props, "velocity");
  if (vel) {
    single("planner speed |f(x, x*)|, certified", vel, "upper_bound_world", Rounding::kUp, " " + unit + "/s");
    single("planner speed, model units", vel, "upper_bound", Rounding::kUp, " /s");
    if (const auto* at = Find(*vel, "attained")) {
      // Attained: the maximum speed is at least this.
      single("planner speed attained", at, "value_world", Rounding::kDown, " " + unit + "/s");
      if (!rows.empty() && rows.back().quantity == "planner speed attained")
        if (const auto x = PointOf(Find(*at, "x_world"))) rows.back().where = Where(*x);
    }
    single("paper's structural speed bound", vel, "paper_bound_world", Rounding::kUp, " " + unit + "/s");
    single("lambda", vel, "lambda", Rounding::kNearest, " 1/s");
    if (const auto* ft = Find(*vel, "finite_time")) {
      const auto a = NumberAt(*ft, "lower_bound_world"), b = NumberAt(*ft, "upper_bound_world");
      if (a && b)
        rows.push_back({"finite-time speed bound",
                        "[" + internal::FormatLower(*a) + ", " + internal::FormatUpper(*b) + "] " + unit + "/s",
                        internal::FormatLowerExact(*a) + ", " + internal::FormatUpperExact(*b), ""});
    }
  }
  const auto* st = Find(props, "stability");
  if (st) {
    bounds("overshoot constant kappa", Find(*st, "kappa"), "");
    single("structural kappa nu_g / mu_g", st, "kappa_structural", Rounding::kUp, "");
  }
  const auto* bar = Find(props, "barrier");
  if (bar) {
    single("max push-forward residual", bar, "max_pushforward_residual", Rounding::kUp, "");
    single("min barrier margin (units of lambda r^2)", bar, "min_barrier_margin", Rounding::kDown, "");
    if (const auto m = NumberAt(*bar, "min_barrier_margin"); m && *m < 0 && !rows.empty())
      rows.back().bound +=
          " (negative only by the rounding of an identity: the exact flow's margin is >= 0 by "
          "Prop. 1; this is -4 x the proved push-forward residual of the implemented LU solve)";
  }
  if (rows.empty()) return;
  o << "<h2 id=\"constants\">Certified constants</h2>\n<div class=\"table-wrap\"><table class=\"constants\"><thead><tr>"
       "<th>Quantity</th><th>Bound (rounded)</th><th>Exact</th><th>Attained at (world)</th></tr></thead><tbody>\n";
  for (const auto& r : rows) {
    const std::size_t bar = r.where.find('|');
    const std::string shown = bar == std::string::npos ? r.where : r.where.substr(0, bar);
    const std::string exact = bar == std::string::npos ? r.where : r.where.substr(bar + 1);
    o << "<tr><td>" << H(r.quantity) << "</td><td class=\"result\"><span class=\"num\">" << H(r.bound)
      << "</span></td><td><span class=\"val\">" << H(r.exact) << "</span></td><td><span class=\"num\""
      << (shown.empty() ? "" : " title=\"" + H(exact) + "\"") << ">" << H(shown) << "</span></td></tr>\n";
  }
  o << "</tbody></table></div>\n";
}

}  // namespace

std::string RenderHtml(const nlohmann::json& c) {
  internal::ValidateCertificate(c);
  const std::string verdict = *StringAt(c, "verdict");
  const std::string upper = internal::VerdictHeading(c);
  const nlohmann::json& properties = internal::Properties(c);
  const std::string model = internal::ModelName(c);

  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
    << "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
    << "<meta name=\"generator\" content=\"diffeocert\">\n"
    << "<title>diffeocert: " << H(upper) << " - " << H(model) << "</title>\n"
    << "<style>" << kStyle << "</style>\n</head>\n<body>\n<main>\n";
  o << "<h1>Safety certificate for <span class=\"model\">" << H(model) << "</span></h1>\n";
  {
    std::string sub;
    if (const auto n = StringAt(c, "property_name")) sub += "Property " + *n;
    if (const auto d = StringAt(c, "property_description")) sub += (sub.empty() ? "" : ": ") + *d;
    if (const std::string set = internal::SafeSetWords(c); !set.empty())
      sub += (sub.empty() ? "" : ". ") + std::string("Safe set: ") + set + ".";
    if (!sub.empty()) o << "<p class=\"subtitle\">" << H(sub) << "</p>\n";
  }

  // Banner: the verdict, what it means in words, the key numbers.
  o << "<section class=\"banner verdict-" << H(verdict) << "\" id=\"verdict\">"
    << "<div class=\"verdict\">" << H(upper) << "</div>"
    << "<p class=\"headline\">" << H(internal::Headline(c)) << "</p>";
  if (const auto cov = AdviseCoverage(c))
    o << "<p class=\"coverage" << (cov->low ? " coverage-low" : "") << "\" id=\"coverage-advice\">"
      << (cov->low ? "<strong>Low coverage:</strong> " : "") << H(cov->text) << ".</p>";
  const auto facts = internal::KeyFacts(c);
  if (!facts.empty()) {
    o << "<ul class=\"facts\">";
    for (const auto& f : facts) {
      o << "<li><span class=\"label\">" << H(f.label) << "</span><span class=\"value\"";
      if (!f.exact.empty()) o << " title=\"" << H(f.exact) << "\"";
      o << ">" << H(f.readable) << "</span>";
      if (!f.note.empty()) o << "<span class=\"note\">" << H(f.note) << "</span>";
      o << "</li>";
    }
    o << "</ul>";
  }
  if (const auto e = StringAt(c, "explanation")) o << "<p class=\"explanation\">Engine: " << H(*e) << "</p>";
  o << "</section>\n";
  if (const std::string next = internal::NextStep(c); !next.empty())
    o << "<p class=\"next-step\" id=\"next-step\"><strong>Next step:</strong> " << H(next) << "</p>\n";

  // Properties table, rounded for reading; exact numbers in the tooltip and the details.
  o << "<h2 id=\"properties\">Properties</h2>\n";
  if (properties.empty()) {
    o << "<p class=\"note\">This certificate lists no properties.</p>\n";
  } else {
    o << "<div class=\"table-wrap\"><table class=\"properties\"><thead><tr><th>Property</th><th>Status</th>"
         "<th>Statement</th><th>Result (rounded)</th><th>Method</th><th>Time</th></tr></thead><tbody>\n";
    for (const internal::PropertyRow& row : internal::PropertyRows(c)) {
      const nlohmann::json& p = *row.property;
      o << "<tr class=\"property\" id=\"property-" << H(row.name) << "\"><td class=\"name\"><code>" << H(row.name)
        << "</code></td><td class=\"status-cell\"><span class=\"status " << StatusClass(row.status) << "\">"
        << H(row.status) << "</span></td><td class=\"statement\">" << H(row.statement) << "</td>"
        << "<td class=\"result\"><span class=\"num\"" << (row.exact.empty() ? "" : " title=\"" + H(row.exact) + "\"")
        << ">" << H(row.result) << "</span></td>"
        << "<td class=\"method\" title=\"" << H(StringAt(p, "method").value_or("")) << "\">" << H(row.method) << "</td>"
        << "<td class=\"time\">" << (row.seconds ? H(internal::FormatSeconds(*row.seconds)) : "") << "</td></tr>\n";
    }
    o << "</tbody></table></div>\n";
    for (const auto& [name, p] : properties.items()) {
      const auto* w = Find(p, "witness");
      if (!w) continue;
      o << "<p class=\"witness-line\"><strong>Witness for <code>" << H(name) << "</code>:</strong> ";
      if (const auto at = PointOf(Find(*w, "x_world")))
        o << "x = <span class=\"num\">(" << H(FormatNumber((*at)[0])) << ", " << H(FormatNumber((*at)[1]))
          << ")</span> (world)";
      if (const auto v = NumberAt(*w, "value")) o << ", value <span class=\"num\">" << H(FormatNumber(*v)) << "</span>";
      o << "</p>\n";
    }
  }
  ConstantsSection(o, c);

  o << "<h2 id=\"figures\">Figures</h2>\n";
  if (const auto* wkt = FindPath(c, {"safe_set", "wkt"})) {
    try {
      if (!wkt->is_string()) ThrowDataError("safe_set.wkt: expected a string");
      internal::ParseWkt(wkt->get<std::string>());
    } catch (const std::exception& e) {
      o << "<p class=\"warning\">The safe set's WKT could not be drawn: " << H(e.what()) << "</p>\n";
    }
  }
  const std::vector<Figure> figures = RenderFigures(c, "fig");
  if (figures.empty())
    o << "<p class=\"note\">This certificate has no figure data (safe_set.wkt, figures): no figures. "
         "<code>diffeocert certify</code> computes it when it writes <code>--html</code> or <code>--figures</code>, "
         "or with <code>--with-figures</code>.</p>\n";
  int number = 0;
  for (const auto& f : figures)
    o << "<figure class=\"figure\" id=\"figure-" << H(f.name) << "\">" << f.svg << "<figcaption><strong>Figure "
      << ++number << ".</strong> " << H(f.caption) << "</figcaption></figure>\n";

  if (!properties.empty()) {
    o << "<h2 id=\"details\">Details (exact values)</h2>\n";
    for (const auto& [name, p] : properties.items()) {
      o << "<details class=\"property-details\"><summary><code>" << H(name) << "</code>: " << H(internal::StatusOf(p))
        << "</summary>";
      ValueHtml(o, p);
      o << "</details>\n";
    }
  }

  InputsSection(o, c);
  o << "<footer><p class=\"note\">Generated by diffeocert";
  if (const auto* v = FindPath(c, {"tool", "version"})) o << ' ' << H(FormatValue(*v));
  o << " from a " << H(*StringAt(c, "schema")) << " certificate. The table rounds numbers for reading; the details "
    << "and the certificate JSON hold every digit (shortest round-trip "
       "form).</p></footer>\n</main>\n</body>\n</html>\n";
  return o.str();
}

}  // namespace diffeocert::reports
