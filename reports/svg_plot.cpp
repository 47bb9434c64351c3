#include <diffeocert/reports/svg_plot.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <diffeocert/reports/report_util.h>

namespace diffeocert::reports::svg {

namespace {

std::string F(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

std::string H(const std::string& s) { return internal::EscapeXml(s); }

std::string StyleAttrs(const Style& s) {
  std::string a = " stroke=\"" + H(s.stroke) + "\" fill=\"" + H(s.fill) + "\"";
  if (s.stroke != "none") a += " stroke-width=\"" + F(s.stroke_width) + "\"";
  if (!s.dash.empty()) a += " stroke-dasharray=\"" + H(s.dash) + "\"";
  if (s.fill_opacity < 1) a += " fill-opacity=\"" + F(s.fill_opacity) + "\"";
  if (s.stroke_opacity < 1) a += " stroke-opacity=\"" + F(s.stroke_opacity) + "\"";
  return a;
}

std::string ClassAttr(const std::string& c) { return c.empty() ? "" : " class=\"" + H(c) + "\""; }

constexpr double kCharWidth = 6.6;  // 12 px sans-serif, average advance
constexpr double kBottomAxis = 44;  // tick labels and the x label
constexpr double kLegendRow = 20;

bool Finite(const Point& p) { return std::isfinite(p[0]) && std::isfinite(p[1]); }

}  // namespace

std::vector<double> Plot::NiceTicks(double lo, double hi, int target) {
  std::vector<double> out;
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi) || target < 1) return out;
  const double raw = (hi - lo) / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  const double first = std::ceil(lo / step - 1e-9) * step;
  for (int k = 0; k < 100; ++k) {
    const double v = first + k * step;
    if (v > hi + step * 1e-9) break;
    out.push_back(std::fabs(v) < step * 1e-9 ? 0.0 : v);
  }
  return out;
}

std::string Plot::TickLabel(double value, double step) {
  char buf[48];
  const double a = std::max(std::fabs(value), std::fabs(step));
  if (a >= 1e5 || (a < 1e-3 && a > 0)) {
    std::snprintf(buf, sizeof buf, "%.3g", value);
    return buf;
  }
  int decimals = 0;
  if (step > 0) {
    decimals = std::max(0, static_cast<int>(std::ceil(-std::log10(step) - 1e-9)));
    // 2.5 x 10^k needs one decimal more than 10^k.
    const double scaled = step * std::pow(10.0, decimals);
    if (std::fabs(scaled - std::round(scaled)) > 1e-6) ++decimals;
  }
  std::snprintf(buf, sizeof buf, "%.*f", std::min(decimals, 8), value);
  std::string s = buf;
  if (s == "-0" || s.rfind("-0.", 0) == 0) {
    bool zero = s.find_first_not_of("-0.") == std::string::npos;
    if (zero) s = s.substr(1);
  }
  return s;
}

Plot::Plot(Axis x, Axis y, PlotOptions options) : x_(std::move(x)), y_(std::move(y)), options_(std::move(options)) {
  auto widen = [](Axis& a) {
    if (!std::isfinite(a.lo) || !std::isfinite(a.hi)) a.lo = 0, a.hi = 1;
    if (a.hi < a.lo) std::swap(a.lo, a.hi);
    if (!(a.hi > a.lo)) {
      const double d = std::max(1.0, std::fabs(a.lo) * 0.1);
      a.lo -= d / 2;
      a.hi += d / 2;
    }
  };
  widen(x_);
  widen(y_);
  if (options_.title.empty()) top_ = 14;
  right_ = options_.right_margin;
  plot_w_ = options_.width - left_ - right_;
  plot_h_ = options_.plot_height;
  if (options_.equal_aspect) {
    const double dx = x_.hi - x_.lo, dy = y_.hi - y_.lo;
    // The plot area takes the data's shape within [plot_w x 0.45 plot_w, plot_w x plot_height].
    plot_h_ = std::clamp(plot_w_ * dy / dx, 0.45 * plot_w_, options_.plot_height);
    const double scale = std::min(plot_w_ / dx, plot_h_ / dy);
    const double wx = plot_w_ / scale, wy = plot_h_ / scale;
    const double cx = 0.5 * (x_.lo + x_.hi), cy = 0.5 * (y_.lo + y_.hi);
    x_.lo = cx - wx / 2, x_.hi = cx + wx / 2;
    y_.lo = cy - wy / 2, y_.hi = cy + wy / 2;
  }
}

double Plot::X(double x) const { return left_ + (x - x_.lo) / (x_.hi - x_.lo) * plot_w_; }
double Plot::Y(double y) const { return top_ + (y_.hi - y) / (y_.hi - y_.lo) * plot_h_; }

void Plot::Polyline(const std::vector<Point>& pts, const Style& style, const std::string& css_class) {
  std::ostringstream o;
  o << "<polyline" << ClassAttr(css_class) << StyleAttrs(style) << " stroke-linejoin=\"round\" points=\"";
  bool first = true;
  int n = 0;
  for (const auto& p : pts) {
    if (!Finite(p)) continue;
    o << (first ? "" : " ") << F(X(p[0])) << ',' << F(Y(p[1]));
    first = false;
    ++n;
  }
  o << "\"/>\n";
  if (n >= 2) body_ += o.str();
}

void Plot::Rings(const std::vector<std::vector<Point>>& rings, const Style& style, const std::string& css_class) {
  std::ostringstream o;
  o << "<path" << ClassAttr(css_class) << StyleAttrs(style) << " fill-rule=\"evenodd\" stroke-linejoin=\"round\" d=\"";
  int n = 0;
  for (const auto& ring : rings) {
    bool first = true;
    for (const auto& p : ring) {
      if (!Finite(p)) continue;
      o << (first ? "M" : " L") << F(X(p[0])) << ' ' << F(Y(p[1]));
      first = false;
      ++n;
    }
    if (!first) o << " Z ";
  }
  o << "\"/>\n";
  if (n >= 3) body_ += o.str();
}

std::string Plot::MarkerSvg(double x, double y, Shape shape, double size, const Style& style,
                            const std::string& css_class) const {
  std::ostringstream o;
  const double s = size / 2;
  switch (shape) {
    case Shape::kCircle:
      o << "<circle" << ClassAttr(css_class) << StyleAttrs(style) << " cx=\"" << F(x) << "\" cy=\"" << F(y) << "\" r=\""
        << F(s) << "\"/>";
      break;
    case Shape::kSquare:
      o << "<rect" << ClassAttr(css_class) << StyleAttrs(style) << " x=\"" << F(x - s) << "\" y=\"" << F(y - s)
        << "\" width=\"" << F(size) << "\" height=\"" << F(size) << "\"/>";
      break;
    case Shape::kCross:
      o << "<path" << ClassAttr(css_class) << StyleAttrs(style) << " stroke-linecap=\"round\" d=\"M" << F(x - s) << ' '
        << F(y - s) << " L" << F(x + s) << ' ' << F(y + s) << " M" << F(x - s) << ' ' << F(y + s) << " L" << F(x + s)
        << ' ' << F(y - s) << "\"/>";
      break;
    case Shape::kDiamond:
      o << "<polygon" << ClassAttr(css_class) << StyleAttrs(style) << " points=\"" << F(x) << ',' << F(y - s) << ' '
        << F(x + s) << ',' << F(y) << ' ' << F(x) << ',' << F(y + s) << ' ' << F(x - s) << ',' << F(y) << "\"/>";
      break;
    case Shape::kTriangle:
      o << "<polygon" << ClassAttr(css_class) << StyleAttrs(style) << " points=\"" << F(x) << ',' << F(y - s) << ' '
        << F(x + s) << ',' << F(y + s * 0.8) << ' ' << F(x - s) << ',' << F(y + s * 0.8) << "\"/>";
      break;
    case Shape::kStar: {
      o << "<polygon" << ClassAttr(css_class) << StyleAttrs(style) << " points=\"";
      for (int k = 0; k < 10; ++k) {
        const double rad = k % 2 == 0 ? s : s * 0.42;
        const double th = -M_PI / 2 + k * M_PI / 5;
        o << (k ? " " : "") << F(x + rad * std::cos(th)) << ',' << F(y + rad * std::sin(th));
      }
      o << "\"/>";
      break;
    }
  }
  return o.str();
}

void Plot::Marker(const Point& at, Shape shape, double size, const Style& style, const std::string& css_class) {
  if (!Finite(at)) return;
  overlay_ += MarkerSvg(X(at[0]), Y(at[1]), shape, size, style, css_class) + "\n";
}

void Plot::Circle(const Point& c, double radius, const Style& style, const std::string& css_class) {
  if (!Finite(c) || !(radius > 0)) return;
  std::ostringstream o;
  o << "<ellipse" << ClassAttr(css_class) << StyleAttrs(style) << " cx=\"" << F(X(c[0])) << "\" cy=\"" << F(Y(c[1]))
    << "\" rx=\"" << F(std::fabs(X(c[0] + radius) - X(c[0]))) << "\" ry=\"" << F(std::fabs(Y(c[1] + radius) - Y(c[1])))
    << "\"/>\n";
  body_ += o.str();
}

void Plot::Cell(double x0, double y0, double x1, double y1, const std::string& fill, const std::string& css_class,
                double min_px) {
  // A hair wider than the cell so neighbours do not show seams.
  const double w = std::max(std::fabs(X(x1) - X(x0)) + 0.3, min_px),
               h = std::max(std::fabs(Y(y1) - Y(y0)) + 0.3, min_px);
  const double cx = 0.5 * (X(x0) + X(x1)), cy = 0.5 * (Y(y0) + Y(y1));
  body_ += "<rect" + ClassAttr(css_class) + " x=\"" + F(cx - w / 2) + "\" y=\"" + F(cy - h / 2) + "\" width=\"" + F(w) +
           "\" height=\"" + F(h) + "\" fill=\"" + H(fill) + "\"/>\n";
}

void Plot::HorizontalLine(double y, const Style& style, const std::string& label, const std::string& css_class) {
  if (!std::isfinite(y) || y < y_.lo || y > y_.hi) return;
  body_ += "<line" + ClassAttr(css_class) + StyleAttrs(style) + " x1=\"" + F(X(x_.lo)) + "\" y1=\"" + F(Y(y)) +
           "\" x2=\"" + F(X(x_.hi)) + "\" y2=\"" + F(Y(y)) + "\"/>\n";
  if (!label.empty())
    overlay_ += "<text x=\"" + F(X(x_.hi) - 4) + "\" y=\"" + F(Y(y) - 5) + "\" text-anchor=\"end\" fill=\"" +
                H(style.stroke) + "\">" + H(label) + "</text>\n";
}

void Plot::VerticalLine(double x, const Style& style, const std::string& label, const std::string& css_class) {
  if (!std::isfinite(x) || x < x_.lo || x > x_.hi) return;
  body_ += "<line" + ClassAttr(css_class) + StyleAttrs(style) + " x1=\"" + F(X(x)) + "\" y1=\"" + F(Y(y_.lo)) +
           "\" x2=\"" + F(X(x)) + "\" y2=\"" + F(Y(y_.hi)) + "\"/>\n";
  if (!label.empty())
    overlay_ += "<text x=\"" + F(X(x) + 4) + "\" y=\"" + F(Y(y_.hi) + 14) + "\" fill=\"" + H(style.stroke) + "\">" +
                H(label) + "</text>\n";
}

void Plot::Label(const Point& at, const std::string& text, const std::string& color, bool below) {
  if (!Finite(at)) return;
  const double x = X(at[0]), y = Y(at[1]);
  const double w = kCharWidth * static_cast<double>(text.size());
  const double right_edge = left_ + plot_w_;
  std::string anchor = "start";
  double tx = x + 9;
  if (tx + w > right_edge) {
    if (x - 9 - w >= left_) {
      anchor = "end";
      tx = x - 9;
    } else {
      anchor = "middle";
      tx = std::clamp(x, left_ + w / 2, std::max(left_ + w / 2, right_edge - w / 2));
    }
  }
  const double ty = std::clamp(below ? y + 17 : y - 7, top_ + 12, top_ + plot_h_ - 4);
  // A white halo keeps the label readable over lines.
  overlay_ += "<text x=\"" + F(tx) + "\" y=\"" + F(ty) + "\" text-anchor=\"" + anchor +
              "\" stroke=\"#ffffff\" stroke-width=\"3\" stroke-linejoin=\"round\" paint-order=\"stroke\" fill=\"" +
              H(color) + "\">" + H(text) + "</text>\n";
}

void Plot::LegendLine(const std::string& label, const Style& style) {
  legend_.push_back({label, style, LegendKind::kLine, Shape::kCircle});
}
void Plot::LegendPatch(const std::string& label, const Style& style) {
  legend_.push_back({label, style, LegendKind::kPatch, Shape::kSquare});
}
void Plot::LegendMarker(const std::string& label, Shape shape, const Style& style) {
  legend_.push_back({label, style, LegendKind::kMarker, shape});
}

void Plot::ColorBar(const std::vector<std::string>& stops, double lo, double hi,
                    const std::vector<std::pair<double, std::string>>& ticks, const std::string& label) {
  if (stops.size() < 2 || !(hi > lo)) return;
  colorbar_ = ColorBarSpec{stops, lo, hi, ticks, label};
}

std::string Plot::Render() const {
  std::ostringstream o;
  // Legend rows: entries flow left to right, wrapping at the figure width.
  std::vector<std::vector<const LegendEntry*>> rows(legend_.empty() ? 0 : 1);
  double used = 0;
  for (const auto& e : legend_) {
    const double w = 30 + kCharWidth * static_cast<double>(e.label.size()) + 18;
    if (used > 0 && left_ + used + w > options_.width - 8) {
      rows.emplace_back();
      used = 0;
    }
    rows.back().push_back(&e);
    used += w;
  }
  const double height = top_ + plot_h_ + kBottomAxis + kLegendRow * static_cast<double>(rows.size()) + 8;
  const std::string aria = options_.aria_label.empty() ? options_.title : options_.aria_label;
  const std::string clip = H(options_.id) + "-clip";
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" id=\"" << H(options_.id) << "\" width=\"" << F(options_.width)
    << "\" height=\"" << F(height) << "\" viewBox=\"0 0 " << F(options_.width) << ' ' << F(height)
    << "\" role=\"img\" aria-label=\"" << H(aria)
    << "\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\" font-size=\"12\">\n";
  o << "<rect x=\"0\" y=\"0\" width=\"" << F(options_.width) << "\" height=\"" << F(height)
    << "\" fill=\"#ffffff\"/>\n";
  if (!options_.title.empty())
    o << "<text class=\"title\" x=\"" << F(left_)
      << "\" y=\"20\" font-size=\"14\" font-weight=\"bold\" fill=\"#1f2328\">" << H(options_.title) << "</text>\n";
  o << "<defs><clipPath id=\"" << clip << "\"><rect x=\"" << F(left_) << "\" y=\"" << F(top_) << "\" width=\""
    << F(plot_w_) << "\" height=\"" << F(plot_h_) << "\"/></clipPath></defs>\n";

  // Grid and ticks.
  const std::vector<double> xt = NiceTicks(x_.lo, x_.hi, std::max(3, static_cast<int>(plot_w_ / 90)));
  const std::vector<double> yt = NiceTicks(y_.lo, y_.hi, std::max(3, static_cast<int>(plot_h_ / 60)));
  const double xstep = xt.size() > 1 ? xt[1] - xt[0] : 0, ystep = yt.size() > 1 ? yt[1] - yt[0] : 0;
  o << "<g class=\"grid\" stroke=\"#eaeef2\" stroke-width=\"1\">";
  for (double v : xt)
    o << "<line x1=\"" << F(X(v)) << "\" y1=\"" << F(top_) << "\" x2=\"" << F(X(v)) << "\" y2=\"" << F(top_ + plot_h_)
      << "\"/>";
  for (double v : yt)
    o << "<line x1=\"" << F(left_) << "\" y1=\"" << F(Y(v)) << "\" x2=\"" << F(left_ + plot_w_) << "\" y2=\"" << F(Y(v))
      << "\"/>";
  o << "</g>\n";
  o << "<g class=\"data\" clip-path=\"url(#" << clip << ")\">\n" << body_ << "</g>\n";
  o << "<rect class=\"frame\" x=\"" << F(left_) << "\" y=\"" << F(top_) << "\" width=\"" << F(plot_w_) << "\" height=\""
    << F(plot_h_) << "\" fill=\"none\" stroke=\"#57606a\" stroke-width=\"1\"/>\n";
  o << "<g class=\"ticks\" fill=\"#1f2328\" stroke=\"none\">";
  for (double v : xt) {
    o << "<line x1=\"" << F(X(v)) << "\" y1=\"" << F(top_ + plot_h_) << "\" x2=\"" << F(X(v)) << "\" y2=\""
      << F(top_ + plot_h_ + 5) << "\" stroke=\"#57606a\"/>";
    o << "<text class=\"tick-x\" x=\"" << F(X(v)) << "\" y=\"" << F(top_ + plot_h_ + 18) << "\" text-anchor=\"middle\">"
      << H(TickLabel(v, xstep)) << "</text>";
  }
  for (double v : yt) {
    o << "<line x1=\"" << F(left_ - 5) << "\" y1=\"" << F(Y(v)) << "\" x2=\"" << F(left_) << "\" y2=\"" << F(Y(v))
      << "\" stroke=\"#57606a\"/>";
    o << "<text class=\"tick-y\" x=\"" << F(left_ - 8) << "\" y=\"" << F(Y(v) + 4) << "\" text-anchor=\"end\">"
      << H(TickLabel(v, ystep)) << "</text>";
  }
  o << "</g>\n";
  o << "<text class=\"axis-label x-label\" x=\"" << F(left_ + plot_w_ / 2) << "\" y=\"" << F(top_ + plot_h_ + 36)
    << "\" text-anchor=\"middle\" fill=\"#1f2328\">" << H(x_.label) << "</text>\n";
  o << "<text class=\"axis-label y-label\" x=\"16\" y=\"" << F(top_ + plot_h_ / 2) << "\" text-anchor=\"middle\" "
    << "transform=\"rotate(-90 16 " << F(top_ + plot_h_ / 2) << ")\" fill=\"#1f2328\">" << H(y_.label) << "</text>\n";
  o << "<g class=\"overlay\">\n" << overlay_ << "</g>\n";

  if (colorbar_) {
    const ColorBarSpec& cb = *colorbar_;
    const std::string gid = H(options_.id) + "-colorbar";
    o << "<defs><linearGradient id=\"" << gid << "\" x1=\"0\" y1=\"1\" x2=\"0\" y2=\"0\">";
    for (std::size_t k = 0; k < cb.stops.size(); ++k)
      o << "<stop offset=\"" << F(static_cast<double>(k) / (cb.stops.size() - 1)) << "\" stop-color=\""
        << H(cb.stops[k]) << "\"/>";
    o << "</linearGradient></defs>\n";
    const double bx = left_ + plot_w_ + 14, bw = 14;
    o << "<g class=\"colorbar\"><rect x=\"" << F(bx) << "\" y=\"" << F(top_) << "\" width=\"" << F(bw) << "\" height=\""
      << F(plot_h_) << "\" fill=\"url(#" << gid << ")\" stroke=\"#57606a\"/>";
    for (const auto& [v, text] : cb.ticks) {
      const double t = (v - cb.lo) / (cb.hi - cb.lo);
      if (t < -1e-9 || t > 1 + 1e-9) continue;
      const double y = top_ + (1 - t) * plot_h_;
      o << "<line x1=\"" << F(bx + bw) << "\" y1=\"" << F(y) << "\" x2=\"" << F(bx + bw + 4) << "\" y2=\"" << F(y)
        << "\" stroke=\"#57606a\"/><text x=\"" << F(bx + bw + 6) << "\" y=\"" << F(y + 4) << "\" fill=\"#1f2328\">"
        << H(text) << "</text>";
    }
    const double lx = bx + bw + 62;
    o << "<text x=\"" << F(lx) << "\" y=\"" << F(top_ + plot_h_ / 2)
      << "\" text-anchor=\"middle\" transform=\"rotate(-90 " << F(lx) << ' ' << F(top_ + plot_h_ / 2)
      << ")\" fill=\"#1f2328\">" << H(cb.label) << "</text></g>\n";
  }

  // Legend.
  if (!rows.empty()) {
    o << "<g class=\"legend\">\n";
    double y = top_ + plot_h_ + kBottomAxis + 10;
    for (const auto& row : rows) {
      double x = left_;
      for (const LegendEntry* e : row) {
        const Style& s = e->style;
        if (e->kind == LegendKind::kLine) {
          o << "<line x1=\"" << F(x) << "\" y1=\"" << F(y) << "\" x2=\"" << F(x + 24) << "\" y2=\"" << F(y) << "\""
            << StyleAttrs(s) << "/>";
        } else if (e->kind == LegendKind::kPatch) {
          Style p = s;
          o << "<rect x=\"" << F(x + 2) << "\" y=\"" << F(y - 6) << "\" width=\"20\" height=\"12\"" << StyleAttrs(p)
            << "/>";
        } else {
          o << MarkerSvg(x + 12, y, e->shape, 11, s, "");
        }
        o << "<text x=\"" << F(x + 30) << "\" y=\"" << F(y + 4) << "\" fill=\"#1f2328\">" << H(e->label) << "</text>\n";
        x += 30 + kCharWidth * static_cast<double>(e->label.size()) + 18;
      }
      y += kLegendRow;
    }
    o << "</g>\n";
  }
  o << "</svg>";
  return o.str();
}

std::string SequentialColor(double t) {
  // Five stops from dark blue through teal and green to yellow (viridis-like).
  static const double stops[5][3] = {{68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
  if (!std::isfinite(t)) t = 0;
  t = std::clamp(t, 0.0, 1.0) * 4;
  const int k = std::min(3, static_cast<int>(t));
  const double u = t - k;
  char buf[8];
  int rgb[3];
  for (int c = 0; c < 3; ++c) rgb[c] = static_cast<int>(std::lround(stops[k][c] + u * (stops[k + 1][c] - stops[k][c])));
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", rgb[0], rgb[1], rgb[2]);
  return buf;
}

}  // namespace diffeocert::reports::svg
