#include "reports/html_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>

#include "reports/report_util.h"
#include "src/error.h"

namespace diffeocert::reports {

namespace {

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
h1{font-size:1.3rem;margin:1.2rem 0 .4rem}h2{font-size:1.15rem;margin:1.6rem 0 .5rem;border-bottom:1px solid #d0d7de;padding-bottom:.2rem}
.banner{padding:1rem 1.2rem;border-radius:8px;border:2px solid;margin:1rem 0}
.banner .verdict{font-size:1.6rem;font-weight:700;letter-spacing:.05em}
.banner p{margin:.3rem 0}
.verdict-certified{background:#dafbe1;border-color:#1a7f37;color:#0f5323}
.verdict-violated{background:#ffebe9;border-color:#cf222e;color:#82071e}
.verdict-inconclusive{background:#fff8c5;border-color:#bf8700;color:#6c4400}
table{border-collapse:collapse;width:100%;font-size:.92rem}
th,td{border:1px solid #d0d7de;padding:.3rem .5rem;text-align:left;vertical-align:top}
th{background:#f6f8fa}
table.kv{width:auto}table.kv th{font-weight:600;white-space:nowrap}
.status{display:inline-block;padding:0 .45rem;border-radius:1rem;font-weight:600;font-size:.85rem;border:1px solid}
.status-certified{background:#dafbe1;color:#0f5323;border-color:#1a7f37}
.status-violated{background:#ffebe9;color:#82071e;border-color:#cf222e}
.status-inconclusive{background:#fff8c5;color:#6c4400;border-color:#bf8700}
.status-measured{background:#ddf4ff;color:#0a3069;border-color:#218bff}
.status-unknown{background:#eaeef2;color:#24292f;border-color:#6e7781}
code,.num{font-family:ui-monospace,SFMono-Regular,Menlo,Consolas,monospace;font-size:.88em;word-break:break-all}
details{margin:.4rem 0}summary{cursor:pointer;font-weight:600}
pre{white-space:pre-wrap;word-break:break-all;background:#f6f8fa;padding:.5rem;border-radius:4px;max-height:20rem;overflow:auto}
figure{margin:1rem 0}figcaption{font-size:.88rem;color:#57606a;margin-top:.3rem}
.note{color:#57606a;font-style:italic}.warning{color:#82071e;font-weight:600}
svg{max-width:100%;height:auto;background:#fff;border:1px solid #d0d7de}
svg text{font-family:ui-monospace,Menlo,Consolas,monospace;font-size:11px;fill:#1f2328}
svg .ring{stroke:#1f2328;stroke-width:1.5;stroke-linejoin:round}
svg .ring.outer{fill:#e6f4ea}svg .ring.hole{fill:#ffffff}
svg .x-prime{fill:rgba(9,105,218,.12);stroke:#0969da;stroke-width:1.5}
svg .sample{fill:#8250df}
svg .witness line{stroke:#cf222e;stroke-width:2.5}svg .witness text{fill:#cf222e;font-weight:600}
svg .center{fill:#bf8700;stroke:#6c4400;stroke-width:1}
svg .frame{fill:none;stroke:#d0d7de;stroke-dasharray:3 3}
svg .axis{stroke:#1f2328;stroke-width:1}
svg .proved{fill:#2da44e}svg .gap{fill:#d4a72c}
svg .radius{stroke-width:2.5}svg .radius.status-certified{stroke:#1a7f37}svg .radius.status-violated{stroke:#cf222e}
svg .radius.status-inconclusive,svg .radius.status-unknown,svg .radius.status-measured{stroke:#bf8700}
@media print{.banner{-webkit-print-color-adjust:exact;print-color-adjust:exact}}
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
    o << "<span class=\"num\">" << H(FormatValue(v)) << "</span>";
  }
}

std::string BoundsText(const nlohmann::json& p) {
  const auto lo = NumberAt(p, "lower_bound");
  const auto hi = NumberAt(p, "upper_bound");
  if (lo && hi) return "[" + FormatNumber(*lo) + ", " + FormatNumber(*hi) + "]";
  if (lo) return ">= " + FormatNumber(*lo);
  if (hi) return "<= " + FormatNumber(*hi);
  if (const auto* v = Find(p, "value")) return "value " + FormatValue(*v);
  return "";
}

// ------------------------------------------------------------ figure (a)

struct Marker {
  Point at;
  std::string label;
};

struct Curve {
  std::vector<Point> points;
};

// Curves from [[x,y],...] or [[[x,y],...], ...].
std::vector<Curve> CurvesOf(const nlohmann::json* j) {
  std::vector<Curve> out;
  if (!j || !j->is_array() || j->empty()) return out;
  auto one = [](const nlohmann::json& list) {
    Curve c;
    for (const auto& e : list)
      if (const auto p = PointOf(&e)) c.points.push_back(*p);
    return c;
  };
  if ((*j)[0].is_array() && !(*j)[0].empty() && (*j)[0][0].is_array()) {
    for (const auto& list : *j)
      if (list.is_array()) out.push_back(one(list));
  } else {
    out.push_back(one(*j));
  }
  out.erase(std::remove_if(out.begin(), out.end(), [](const Curve& c) { return c.points.size() < 2; }),
            out.end());
  return out;
}

std::vector<Point> SamplesOf(const nlohmann::json* j) {
  std::vector<Point> out;
  if (!j || !j->is_array()) return out;
  for (const auto& e : *j) {
    if (auto p = PointOf(&e)) out.push_back(*p);
    else if (auto q = PointOf(Find(e, "x_world"))) out.push_back(*q);
  }
  return out;
}

bool InsideRing(const Point& p, const std::vector<Point>& ring) {
  bool in = false;
  for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
    const Point& a = ring[i];
    const Point& b = ring[j];
    if ((a[1] > p[1]) != (b[1] > p[1]) && p[0] < (b[0] - a[0]) * (p[1] - a[1]) / (b[1] - a[1]) + a[0])
      in = !in;
  }
  return in;
}

class Frame {
 public:
  Frame(double minx, double miny, double maxx, double maxy) : minx_(minx), maxy_(maxy) {
    double dx = maxx - minx, dy = maxy - miny;
    if (!(dx > 0)) dx = std::max(1.0, std::fabs(minx) * 0.1);
    if (!(dy > 0)) dy = std::max(1.0, std::fabs(miny) * 0.1);
    minx_ = (maxx + minx) / 2 - dx / 2;
    maxy_ = (maxy + miny) / 2 + dy / 2;
    dx_ = dx;
    dy_ = dy;
    scale_ = std::min((kMaxWidth - 2 * kPad) / dx, (kMaxHeight - 2 * kPad) / dy);
    width_ = dx * scale_ + 2 * kPad;
    height_ = dy * scale_ + 2 * kPad;
  }
  double X(double x) const { return kPad + (x - minx_) * scale_; }
  double Y(double y) const { return kPad + (maxy_ - y) * scale_; }
  double width() const { return width_; }
  double height() const { return height_; }
  double minx() const { return minx_; }
  double maxx() const { return minx_ + dx_; }
  double miny() const { return maxy_ - dy_; }
  double maxy() const { return maxy_; }

 private:
  static constexpr double kMaxWidth = 680, kMaxHeight = 560, kPad = 36;
  double minx_, maxy_, dx_ = 1, dy_ = 1, scale_ = 1, width_ = 0, height_ = 0;
};

std::string Fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

std::string PointText(const Point& p) { return "(" + FormatNumber(p[0]) + ", " + FormatNumber(p[1]) + ")"; }

void SafeSetFigure(std::ostringstream& o, const nlohmann::json& c) {
  std::vector<internal::WktPolygon> polygons;
  std::string wkt_error;
  if (const auto* wkt = FindPath(c, {"safe_set", "wkt"})) {
    try {
      if (!wkt->is_string()) ThrowDataError("safe_set.wkt: expected a string");
      polygons = internal::ParseWkt(wkt->get<std::string>());
    } catch (const std::exception& e) {
      wkt_error = e.what();
    }
  }
  const std::vector<Curve> curves = CurvesOf(FindPath(c, {"figures", "x_prime_boundary_world"}));
  const std::vector<Point> samples = SamplesOf(FindPath(c, {"figures", "boundary_samples"}));
  std::vector<Marker> witnesses;
  for (const auto& [name, p] : internal::Properties(c).items()) {
    const nlohmann::json* w = Find(p, "witness");
    if (!w) continue;
    if (const auto at = PointOf(Find(*w, "x_world"))) {
      const bool clearance = name == "boundary_clearance";
      std::string label = clearance ? "witness" : name + " witness";
      if (const auto v = NumberAt(*w, "value")) label += (clearance ? " |g(x) - c| = " : ": ") + FormatNumber(*v);
      witnesses.push_back({*at, label});
    }
  }
  std::optional<Marker> center;
  if (const auto at = PointOf(Find(c, "center_point"))) {
    center = Marker{*at, "centre point x_c " + PointText(*at)};
  } else if (const auto pre = PointOf(FindPath(c, {"properties", "center_preimage", "preimage_world"}))) {
    center = Marker{*pre, "g^-1(c) " + PointText(*pre)};
  }

  o << "<figure id=\"figure-safe-set\">";
  if (!wkt_error.empty())
    o << "<p class=\"warning\">The safe set's WKT could not be drawn: " << H(wkt_error) << "</p>";
  double minx = INFINITY, miny = INFINITY, maxx = -INFINITY, maxy = -INFINITY;
  auto grow = [&](const Point& p) {
    minx = std::min(minx, p[0]);
    maxx = std::max(maxx, p[0]);
    miny = std::min(miny, p[1]);
    maxy = std::max(maxy, p[1]);
  };
  for (const auto& poly : polygons)
    for (const auto& ring : poly.rings)
      for (const auto& p : ring) grow(p);
  for (const auto& curve : curves)
    for (const auto& p : curve.points) grow(p);
  for (const auto& p : samples) grow(p);
  for (const auto& m : witnesses) grow(m.at);
  if (center) grow(center->at);
  if (!(minx <= maxx)) {
    o << "<p class=\"note\">No geometry in this certificate (safe_set.wkt, figures.x_prime_boundary_world, "
         "witness, centre): figure omitted.</p></figure>";
    return;
  }
  const Frame f(minx, miny, maxx, maxy);
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"safe-set\" width=\"" << Fmt(f.width()) << "\" height=\""
    << Fmt(f.height()) << "\" viewBox=\"0 0 " << Fmt(f.width()) << ' ' << Fmt(f.height())
    << "\" role=\"img\" aria-label=\"safe set in world coordinates\">\n";
  o << "<rect class=\"frame\" x=\"" << Fmt(f.X(f.minx())) << "\" y=\"" << Fmt(f.Y(f.maxy())) << "\" width=\""
    << Fmt(f.X(f.maxx()) - f.X(f.minx())) << "\" height=\"" << Fmt(f.Y(f.miny()) - f.Y(f.maxy())) << "\"/>\n";
  o << "<text x=\"" << Fmt(f.X(f.minx())) << "\" y=\"" << Fmt(f.Y(f.miny()) + 14) << "\">("
    << H(FormatNumber(f.minx())) << ", " << H(FormatNumber(f.miny())) << ")</text>\n";
  o << "<text x=\"" << Fmt(f.X(f.maxx())) << "\" y=\"" << Fmt(f.Y(f.maxy()) - 5) << "\" text-anchor=\"end\">("
    << H(FormatNumber(f.maxx())) << ", " << H(FormatNumber(f.maxy())) << ")</text>\n";

  // One <path> per ring. Holes are painted with the background colour over
  // their outer ring; a polygon inside another's hole (an island) is painted
  // after that hole, so the picture is right without a combined fill path.
  std::vector<std::pair<int, std::size_t>> order;
  for (std::size_t i = 0; i < polygons.size(); ++i) {
    int depth = 0;
    for (std::size_t k = 0; k < polygons.size(); ++k)
      for (std::size_t h = 1; k != i && h < polygons[k].rings.size(); ++h)
        if (InsideRing(polygons[i].rings[0][0], polygons[k].rings[h])) ++depth;
    order.emplace_back(depth, i);
  }
  std::stable_sort(order.begin(), order.end());
  for (const auto& [depth, i] : order) {
    for (std::size_t r = 0; r < polygons[i].rings.size(); ++r) {
      const auto& ring = polygons[i].rings[r];
      o << "<path class=\"ring " << (r == 0 ? "outer" : "hole") << "\" data-polygon=\"" << i << "\" data-ring=\""
        << r << "\" d=\"";
      for (std::size_t k = 0; k < ring.size(); ++k)
        o << (k ? " L" : "M") << Fmt(f.X(ring[k][0])) << ' ' << Fmt(f.Y(ring[k][1]));
      o << " Z\"/>\n";
    }
  }
  for (const auto& curve : curves) {
    o << "<polygon class=\"x-prime\" points=\"";
    for (std::size_t k = 0; k < curve.points.size(); ++k)
      o << (k ? " " : "") << Fmt(f.X(curve.points[k][0])) << ',' << Fmt(f.Y(curve.points[k][1]));
    o << "\"/>\n";
  }
  for (const auto& p : samples)
    o << "<circle class=\"sample\" cx=\"" << Fmt(f.X(p[0])) << "\" cy=\"" << Fmt(f.Y(p[1])) << "\" r=\"1.6\"/>\n";
  // Labels go right of the marker, else left of it, else centred within the figure
  // (monospace 11px: about 6.7px per character).
  auto label = [&](double x, double y, const std::string& text, double dy) {
    const double w = 6.7 * static_cast<double>(text.size());
    double at = x + 9;
    const char* anchor = "start";
    if (x + 9 + w > f.width() - 2 && x - 9 - w >= 2) {
      at = x - 9;
      anchor = "end";
    } else if (x + 9 + w > f.width() - 2) {
      at = std::clamp(x, w / 2 + 2, std::max(w / 2 + 2, f.width() - w / 2 - 2));
      anchor = "middle";
    }
    o << "<text x=\"" << Fmt(at) << "\" y=\"" << Fmt(y + dy) << "\" text-anchor=\"" << anchor << "\">" << H(text)
      << "</text>";
  };
  if (center) {
    const double x = f.X(center->at[0]), y = f.Y(center->at[1]);
    o << "<g class=\"center-marker\"><polygon class=\"center\" points=\"";
    for (int k = 0; k < 10; ++k) {
      const double rad = k % 2 == 0 ? 8.0 : 3.4;
      const double th = -M_PI / 2 + k * M_PI / 5;
      o << (k ? " " : "") << Fmt(x + rad * std::cos(th)) << ',' << Fmt(y + rad * std::sin(th));
    }
    o << "\"/>";
    label(x, y, center->label, 4);
    o << "</g>\n";
  }
  for (std::size_t k = 0; k < witnesses.size(); ++k) {
    const double x = f.X(witnesses[k].at[0]), y = f.Y(witnesses[k].at[1]);
    o << "<g class=\"witness\"><line x1=\"" << Fmt(x - 6) << "\" y1=\"" << Fmt(y - 6) << "\" x2=\"" << Fmt(x + 6)
      << "\" y2=\"" << Fmt(y + 6) << "\"/><line x1=\"" << Fmt(x - 6) << "\" y1=\"" << Fmt(y + 6) << "\" x2=\""
      << Fmt(x + 6) << "\" y2=\"" << Fmt(y - 6) << "\"/>";
    label(x, y, witnesses[k].label, y < f.height() / 2 ? 16 + 13.0 * k : -8 - 13.0 * k);
    o << "</g>\n";
  }
  o << "</svg>\n<figcaption>(a) The safe set X_safe in world coordinates";
  if (!polygons.empty()) {
    std::size_t rings = 0;
    for (const auto& p : polygons) rings += p.rings.size();
    o << " (" << polygons.size() << " polygon" << (polygons.size() == 1 ? "" : "s") << ", " << rings << " ring"
      << (rings == 1 ? "" : "s") << "; holes drawn white)";
  } else {
    o << " (outline not in this certificate)";
  }
  if (!curves.empty()) o << "; blue: the boundary of X' = g^-1(B(c, r))";
  if (!samples.empty()) o << "; purple dots: boundary samples";
  if (!witnesses.empty()) o << "; red cross: the witness, the boundary point closest to the ball, with |g(x) - c|";
  if (center) o << "; star: " << (Find(c, "center_point") ? "the centre point x_c, c = g(x_c)" : "g^-1(c)");
  o << ".</figcaption></figure>\n";
}

// ------------------------------------------------------------ figure (b)

void NumberLine(std::ostringstream& o, const std::string& name, const nlohmann::json& p, std::optional<double> radius) {
  const double lo = *NumberAt(p, "lower_bound"), hi = *NumberAt(p, "upper_bound");
  if (!std::isfinite(lo) || !std::isfinite(hi)) return;
  double a = std::min({0.0, lo, hi, radius.value_or(0.0)});
  double b = std::max({lo, hi, radius.value_or(hi)});
  const double span = b - a > 0 ? b - a : std::max(1.0, std::fabs(b));
  b = a + span * 1.12;
  const double W = 680, L = 40, R = W - 40, axis_y = 66;
  auto X = [&](double v) { return L + (v - a) / (b - a) * (R - L); };
  const std::string status = internal::StatusOf(p);
  o << "<figure class=\"number-line\" id=\"figure-bounds-" << H(name) << "\">"
    << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"124\" viewBox=\"0 0 " << W
    << " 124\" role=\"img\" aria-label=\"bounds of " << H(name) << "\">\n";
  o << "<rect class=\"proved\" x=\"" << Fmt(X(a)) << "\" y=\"" << axis_y - 9 << "\" width=\""
    << Fmt(std::max(0.0, X(lo) - X(a))) << "\" height=\"18\"/>\n";
  const double gx = X(lo), gw = std::max(2.0, X(hi) - X(lo));
  o << "<rect class=\"gap\" x=\"" << Fmt(gx) << "\" y=\"" << axis_y - 9 << "\" width=\"" << Fmt(gw)
    << "\" height=\"18\"/>\n";
  o << "<line class=\"axis\" x1=\"" << Fmt(X(a)) << "\" y1=\"" << axis_y << "\" x2=\"" << Fmt(X(b)) << "\" y2=\""
    << axis_y << "\"/>\n";
  o << "<text x=\"" << Fmt(X(a)) << "\" y=\"" << axis_y + 26 << "\" text-anchor=\"middle\">" << H(FormatNumber(a))
    << "</text>\n";
  auto anchor = [&](double x) { return x > W * 0.5 ? "end" : "start"; };
  o << "<text class=\"lower-label\" x=\"" << Fmt(X(lo)) << "\" y=\"" << axis_y + 26 << "\" text-anchor=\""
    << anchor(X(lo)) << "\">lower bound " << H(FormatNumber(lo)) << "</text>\n";
  o << "<text class=\"upper-label\" x=\"" << Fmt(X(hi)) << "\" y=\"" << axis_y + 42 << "\" text-anchor=\""
    << anchor(X(hi)) << "\">upper bound " << H(FormatNumber(hi)) << "</text>\n";
  if (radius && std::isfinite(*radius)) {
    const double x = X(*radius);
    o << "<line class=\"radius " << StatusClass(status) << "\" x1=\"" << Fmt(x) << "\" y1=\"" << axis_y - 26
      << "\" x2=\"" << Fmt(x) << "\" y2=\"" << axis_y + 12 << "\"/>\n";
    o << "<text class=\"radius-label\" x=\"" << Fmt(x) << "\" y=\"" << axis_y - 32 << "\" text-anchor=\""
      << anchor(x) << "\">r = " << H(FormatNumber(*radius)) << "</text>\n";
  }
  o << "</svg><figcaption>(b) <code>" << H(name) << "</code>: green, proved (everything below the lower bound "
    << H(FormatNumber(lo)) << "); amber, the gap up to the attained upper bound " << H(FormatNumber(hi));
  if (radius) o << "; the line is the radius r = " << H(FormatNumber(*radius)) << " (certified iff r &lt; lower bound, "
                << "violated iff r &gt;= upper bound)";
  o << ".</figcaption></figure>\n";
}

// ------------------------------------------------------------ page

void InputsSection(std::ostringstream& o, const nlohmann::json& c) {
  o << "<h2>Inputs</h2><table class=\"kv inputs\">";
  auto row = [&](const std::string& key, const nlohmann::json* v, bool code = false) {
    if (!v) return;
    o << "<tr><th>" << H(key) << "</th><td>";
    if (code && v->is_string()) o << "<code>" << H(v->get<std::string>()) << "</code>";
    else ValueHtml(o, *v, 1);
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
  row("normalization", Find(c, "normalization"));
  row("centre c (z-space)", Find(c, "center"));
  row("centre point x_c (world)", Find(c, "center_point"));
  row("tool", Find(c, "tool"));
  row("schema", Find(c, "schema"), true);
  static const std::set<std::string> kKnown = {"schema", "verdict", "explanation", "radius", "radius_mode",
                                               "center", "center_point", "model", "safe_set", "normalization",
                                               "tool", "properties", "figures"};
  for (const auto& [k, v] : c.items())
    if (!kKnown.count(k)) row(k, &v);
  o << "</table>\n";
}

}  // namespace

std::string RenderHtml(const nlohmann::json& c) {
  internal::ValidateCertificate(c);
  const std::string verdict = *StringAt(c, "verdict");
  const std::string upper = internal::VerdictHeading(c);
  const auto radius = NumberAt(c, "radius");
  const nlohmann::json& properties = internal::Properties(c);
  const nlohmann::json* model_path = FindPath(c, {"model", "path"});
  const std::string model = model_path && model_path->is_string() ? model_path->get<std::string>() : "";

  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
    << "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
    << "<meta name=\"generator\" content=\"diffeocert\">\n"
    << "<title>diffeocert certificate: " << H(verdict) << (model.empty() ? "" : " - " + H(model)) << "</title>\n"
    << "<style>" << kStyle << "</style>\n</head>\n<body>\n<main>\n";
  o << "<h1>diffeocert certificate</h1>\n";
  o << "<section class=\"banner verdict-" << H(verdict) << "\" id=\"verdict\">"
    << "<div class=\"verdict\">" << H(upper) << "</div>";
  if (const auto e = StringAt(c, "explanation")) o << "<p class=\"explanation\">" << H(*e) << "</p>";
  o << "<p>Radius r = <span class=\"num\">" << (radius ? H(FormatNumber(*radius)) : "n/a") << "</span>";
  if (const auto mode = StringAt(c, "radius_mode")) o << " (" << H(*mode) << ")";
  if (const auto* cz = Find(c, "center")) o << ", centre c = <span class=\"num\">" << H(FormatValue(*cz)) << "</span>";
  o << "</p></section>\n";

  // Properties table.
  o << "<h2>Properties</h2>\n";
  if (properties.empty()) {
    o << "<p class=\"note\">This certificate lists no properties.</p>\n";
  } else {
    o << "<table class=\"properties\"><thead><tr><th>Property</th><th>Status</th><th>Statement</th>"
         "<th>Bounds</th><th>Method</th><th>Time</th></tr></thead><tbody>\n";
    for (const auto& [name, p] : properties.items()) {
      const std::string status = internal::StatusOf(p);
      o << "<tr class=\"property\" id=\"property-" << H(name) << "\"><td><code>" << H(name) << "</code></td>"
        << "<td><span class=\"status " << StatusClass(status) << "\">" << H(status) << "</span></td>"
        << "<td>" << H(StringAt(p, "statement").value_or("")) << "</td>"
        << "<td class=\"num\">" << H(BoundsText(p)) << "</td>"
        << "<td>" << H(StringAt(p, "method").value_or("")) << "</td>"
        << "<td class=\"num\">" << (NumberAt(p, "seconds") ? H(internal::FormatSeconds(*NumberAt(p, "seconds"))) : "")
        << "</td></tr>\n";
    }
    o << "</tbody></table>\n";
    for (const auto& [name, p] : properties.items()) {
      const auto* w = Find(p, "witness");
      if (!w) continue;
      o << "<p class=\"witness-line\"><strong>Witness for <code>" << H(name) << "</code>:</strong> ";
      if (const auto at = PointOf(Find(*w, "x_world"))) o << "x = <span class=\"num\">" << H(PointText(*at)) << "</span> (world)";
      if (const auto v = NumberAt(*w, "value")) o << ", value <span class=\"num\">" << H(FormatNumber(*v)) << "</span>";
      o << "</p>\n";
    }
    o << "<h3>Details</h3>\n";
    for (const auto& [name, p] : properties.items()) {
      o << "<details class=\"property-details\"><summary><code>" << H(name) << "</code>: " << H(internal::StatusOf(p))
        << "</summary>";
      ValueHtml(o, p);
      o << "</details>\n";
    }
  }

  o << "<h2>Figures</h2>\n";
  SafeSetFigure(o, c);
  bool any_line = false;
  for (const auto& [name, p] : properties.items()) {
    if (!NumberAt(p, "lower_bound") || !NumberAt(p, "upper_bound")) continue;
    NumberLine(o, name, p, name == "boundary_clearance" ? radius : std::nullopt);
    any_line = true;
  }
  if (!any_line) o << "<p class=\"note\">No property has both a lower and an upper bound.</p>\n";

  InputsSection(o, c);
  o << "<footer><p class=\"note\">Generated by diffeocert";
  if (const auto* v = FindPath(c, {"tool", "version"})) o << ' ' << H(FormatValue(*v));
  o << " from a " << H(*StringAt(c, "schema")) << " certificate. Numbers are printed with enough digits "
    << "to read back the exact double.</p></footer>\n</main>\n</body>\n</html>\n";
  return o.str();
}

}  // namespace diffeocert::reports
