#include "reports/plan_svg.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "reports/report_util.h"

namespace diffeocert::reports {

namespace {

// Pixel coordinates with two decimals: enough for a figure, compact files.
std::string Px(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.2f", v);
  return buf;
}

std::string Attr(const SvgStyle& s) {
  std::ostringstream o;
  o << " stroke=\"" << internal::EscapeXml(s.stroke.empty() ? "none" : s.stroke) << "\" fill=\""
    << internal::EscapeXml(s.fill.empty() ? "none" : s.fill) << "\" stroke-width=\"" << Px(s.stroke_width) << "\"";
  if (s.opacity < 1) o << " opacity=\"" << Px(s.opacity) << "\"";
  if (!s.dash.empty()) o << " stroke-dasharray=\"" << internal::EscapeXml(s.dash) << "\"";
  return o.str();
}

// A tick label: as few digits as the step needs.
std::string TickLabel(double v, double step) {
  const int digits = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, std::abs(v) < 0.5 * step * 1e-9 ? 0.0 : v);
  return buf;
}

}  // namespace

std::vector<double> NiceTicks(double lo, double hi, int target_count) {
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi) || target_count < 1) return {};
  const double raw = (hi - lo) / target_count;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  double step = p;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * p >= raw) {
      step = m * p;
      break;
    }
  std::vector<double> ticks;
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + 1e-9 * step; v += step) ticks.push_back(v);
  return ticks;
}

SvgPlot::SvgPlot(double x_min, double x_max, double y_min, double y_max, int width_px)
    : x0_(x_min), x1_(x_max), y0_(y_min), y1_(y_max) {
  if (!(x_max > x_min) || !(y_max > y_min) || !std::isfinite(x_min) || !std::isfinite(x_max) ||
      !std::isfinite(y_min) || !std::isfinite(y_max) || width_px < 16)
    throw std::invalid_argument("SvgPlot: empty or non-finite data box");
  plot_w_ = width_px;
  scale_ = plot_w_ / (x1_ - x0_);
  plot_h_ = scale_ * (y1_ - y0_);
}

void SvgPlot::SetAxisLabels(const std::string& x_label, const std::string& y_label) {
  x_label_ = x_label;
  y_label_ = y_label;
}

Eigen::Vector2d SvgPlot::ToPixel(const Eigen::Vector2d& p) const {
  return Eigen::Vector2d(left_ + (p.x() - x0_) * scale_, top_ + (y1_ - p.y()) * scale_);
}

void SvgPlot::Polygon(const std::vector<std::vector<Eigen::Vector2d>>& rings, const SvgStyle& style) {
  std::ostringstream o;
  o << "<path fill-rule=\"evenodd\"" << Attr(style) << " d=\"";
  for (const auto& ring : rings) {
    for (size_t i = 0; i < ring.size(); ++i) {
      const Eigen::Vector2d q = ToPixel(ring[i]);
      o << (i == 0 ? "M" : "L") << Px(q.x()) << " " << Px(q.y());
    }
    if (!ring.empty()) o << "Z";
  }
  o << "\"/>";
  elements_.push_back(o.str());
}

void SvgPlot::Polyline(const std::vector<Eigen::Vector2d>& points, const SvgStyle& style, bool closed) {
  if (points.empty()) return;
  std::ostringstream o;
  o << "<" << (closed ? "polygon" : "polyline") << Attr(style) << " stroke-linejoin=\"round\" points=\"";
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector2d q = ToPixel(points[i]);
    if (!q.allFinite()) continue;
    o << (i ? " " : "") << Px(q.x()) << "," << Px(q.y());
  }
  o << "\"/>";
  elements_.push_back(o.str());
}

std::string SvgPlot::MarkerPath(const Eigen::Vector2d& q, SvgMarker shape, double s) const {
  std::ostringstream o;
  const double h = 0.5 * s;
  switch (shape) {
    case SvgMarker::kCircle:
      o << "M" << Px(q.x() - h) << " " << Px(q.y()) << "a" << Px(h) << " " << Px(h) << " 0 1 0 " << Px(s) << " 0a"
        << Px(h) << " " << Px(h) << " 0 1 0 " << Px(-s) << " 0Z";
      break;
    case SvgMarker::kSquare:
      o << "M" << Px(q.x() - h) << " " << Px(q.y() - h) << "h" << Px(s) << "v" << Px(s) << "h" << Px(-s) << "Z";
      break;
    case SvgMarker::kCross:
      o << "M" << Px(q.x() - h) << " " << Px(q.y() - h) << "L" << Px(q.x() + h) << " " << Px(q.y() + h) << "M"
        << Px(q.x() - h) << " " << Px(q.y() + h) << "L" << Px(q.x() + h) << " " << Px(q.y() - h);
      break;
    case SvgMarker::kTriangle:
      o << "M" << Px(q.x()) << " " << Px(q.y() - h) << "L" << Px(q.x() + h) << " " << Px(q.y() + h) << "L"
        << Px(q.x() - h) << " " << Px(q.y() + h) << "Z";
      break;
  }
  return o.str();
}

void SvgPlot::Marker(const Eigen::Vector2d& at, SvgMarker shape, double size_px, const SvgStyle& style,
                     const std::string& title) {
  const Eigen::Vector2d q = ToPixel(at);
  if (!q.allFinite()) return;
  std::ostringstream o;
  o << "<path" << Attr(style) << " d=\"" << MarkerPath(q, shape, size_px) << "\">";
  if (!title.empty()) o << "<title>" << internal::EscapeXml(title) << "</title>";
  o << "</path>";
  elements_.push_back(o.str());
}

void SvgPlot::Arrow(const Eigen::Vector2d& from, const Eigen::Vector2d& to, const SvgStyle& style, double head_px) {
  const Eigen::Vector2d a = ToPixel(from), b = ToPixel(to);
  if (!a.allFinite() || !b.allFinite()) return;
  const Eigen::Vector2d d = b - a;
  const double len = d.norm();
  std::ostringstream o;
  o << "<path" << Attr(style) << " stroke-linecap=\"round\" d=\"M" << Px(a.x()) << " " << Px(a.y()) << "L" << Px(b.x())
    << " " << Px(b.y());
  if (len > 1e-9) {
    const Eigen::Vector2d u = d / len, v(-u.y(), u.x());
    const double hl = std::min(head_px, 0.6 * len);
    const Eigen::Vector2d l = b - hl * u + 0.5 * hl * v, r = b - hl * u - 0.5 * hl * v;
    o << "M" << Px(l.x()) << " " << Px(l.y()) << "L" << Px(b.x()) << " " << Px(b.y()) << "L" << Px(r.x()) << " "
      << Px(r.y());
  }
  o << "\"/>";
  elements_.push_back(o.str());
}

void SvgPlot::Text(const Eigen::Vector2d& at, const std::string& text, const std::string& color, int size_px) {
  const Eigen::Vector2d q = ToPixel(at);
  std::ostringstream o;
  o << "<text x=\"" << Px(q.x()) << "\" y=\"" << Px(q.y()) << "\" fill=\"" << internal::EscapeXml(color)
    << "\" font-size=\"" << size_px << "\">" << internal::EscapeXml(text) << "</text>";
  elements_.push_back(o.str());
}

void SvgPlot::LegendLine(const std::string& label, const SvgStyle& style) { legend_.push_back({label, style, false}); }

void SvgPlot::LegendMarker(const std::string& label, SvgMarker shape, const SvgStyle& style) {
  legend_.push_back({label, style, true, shape});
}

std::string SvgPlot::ToString() const {
  const double W = left_ + plot_w_ + right_, H = top_ + plot_h_ + bottom_;
  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << Px(W) << "\" height=\"" << Px(H) << "\" viewBox=\"0 0 "
    << Px(W) << " " << Px(H) << "\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\">\n";
  o << "<rect x=\"0\" y=\"0\" width=\"" << Px(W) << "\" height=\"" << Px(H) << "\" fill=\"#ffffff\"/>\n";
  if (!title_.empty())
    o << "<text x=\"" << Px(left_) << "\" y=\"22\" font-size=\"14\" font-weight=\"600\" fill=\"#1f2328\">"
      << internal::EscapeXml(title_) << "</text>\n";
  // Plot area, clipped so that long trajectories stay inside the frame.
  o << "<defs><clipPath id=\"plot-area\"><rect x=\"" << Px(left_) << "\" y=\"" << Px(top_) << "\" width=\""
    << Px(plot_w_) << "\" height=\"" << Px(plot_h_) << "\"/></clipPath></defs>\n";
  o << "<g clip-path=\"url(#plot-area)\">\n";
  for (const std::string& e : elements_) o << e << "\n";
  o << "</g>\n";
  // Axes: frame, ticks, tick labels, titles with units.
  o << "<rect x=\"" << Px(left_) << "\" y=\"" << Px(top_) << "\" width=\"" << Px(plot_w_) << "\" height=\""
    << Px(plot_h_) << "\" fill=\"none\" stroke=\"#1f2328\" stroke-width=\"1\"/>\n";
  o << "<g font-size=\"11\" fill=\"#1f2328\" stroke=\"#1f2328\" stroke-width=\"1\">\n";
  const std::vector<double> xt = NiceTicks(x0_, x1_, std::max(2, static_cast<int>(plot_w_ / 80)));
  const std::vector<double> yt = NiceTicks(y0_, y1_, std::max(2, static_cast<int>(plot_h_ / 60)));
  const double xstep = xt.size() > 1 ? xt[1] - xt[0] : 1.0, ystep = yt.size() > 1 ? yt[1] - yt[0] : 1.0;
  for (double v : xt) {
    const double px = ToPixel(Eigen::Vector2d(v, y0_)).x(), py = top_ + plot_h_;
    o << "<line x1=\"" << Px(px) << "\" y1=\"" << Px(py) << "\" x2=\"" << Px(px) << "\" y2=\"" << Px(py + 5) << "\"/>";
    o << "<text stroke=\"none\" text-anchor=\"middle\" x=\"" << Px(px) << "\" y=\"" << Px(py + 18) << "\">"
      << TickLabel(v, xstep) << "</text>\n";
  }
  for (double v : yt) {
    const double py = ToPixel(Eigen::Vector2d(x0_, v)).y();
    o << "<line x1=\"" << Px(left_ - 5) << "\" y1=\"" << Px(py) << "\" x2=\"" << Px(left_) << "\" y2=\"" << Px(py)
      << "\"/>";
    o << "<text stroke=\"none\" text-anchor=\"end\" x=\"" << Px(left_ - 8) << "\" y=\"" << Px(py + 4) << "\">"
      << TickLabel(v, ystep) << "</text>\n";
  }
  o << "</g>\n";
  if (!x_label_.empty())
    o << "<text x=\"" << Px(left_ + 0.5 * plot_w_) << "\" y=\"" << Px(H - 10)
      << "\" text-anchor=\"middle\" font-size=\"12\" fill=\"#1f2328\">" << internal::EscapeXml(x_label_) << "</text>\n";
  if (!y_label_.empty())
    o << "<text transform=\"translate(16 " << Px(top_ + 0.5 * plot_h_)
      << ") rotate(-90)\" text-anchor=\"middle\" font-size=\"12\" fill=\"#1f2328\">" << internal::EscapeXml(y_label_)
      << "</text>\n";
  // Legend to the right of the plot area.
  double ly = top_ + 8;
  const double lx = left_ + plot_w_ + 14;
  for (const LegendEntry& e : legend_) {
    if (e.marker) {
      o << "<path" << Attr(e.style) << " d=\"" << MarkerPath(Eigen::Vector2d(lx + 10, ly), e.shape, 9) << "\"/>";
    } else {
      o << "<line x1=\"" << Px(lx) << "\" y1=\"" << Px(ly) << "\" x2=\"" << Px(lx + 20) << "\" y2=\"" << Px(ly) << "\""
        << Attr(e.style) << "/>";
    }
    o << "<text x=\"" << Px(lx + 27) << "\" y=\"" << Px(ly + 4) << "\" font-size=\"11\" fill=\"#1f2328\">"
      << internal::EscapeXml(e.label) << "</text>\n";
    ly += 18;
  }
  o << "</svg>\n";
  return o.str();
}

}  // namespace diffeocert::reports
