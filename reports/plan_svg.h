// A small SVG plot in data coordinates (the planner's figures; to be replaced by
// reports/svg_plot.h of the report renderers once it is on main):
// labels and axis titles with units, polygons with holes (even-odd fill),
// polylines, markers, arrows and a legend. Written for the planner's figures
// (`plan --svg`, the gradient-flow figure of the paper's Example 1) and meant
// to be reused by the report renderers. Output is a standalone SVG document;
// every text is XML-escaped. No drawing state beyond the element list.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace diffeocert::reports {

struct SvgStyle {
  std::string stroke = "#1f2328";
  std::string fill = "none";
  double stroke_width = 1.0;   // pixels
  double opacity = 1.0;        // applies to the whole element
  std::string dash;            // SVG stroke-dasharray, e.g. "4 3"; empty: solid
};

enum class SvgMarker { kCircle, kSquare, kCross, kTriangle };

class SvgPlot {
 public:
  // The data box [x_min, x_max] x [y_min, y_max] drawn with equal aspect in a
  // plot area `width_px` wide (the height follows). Throws std::invalid_argument
  // on an empty or non-finite box.
  SvgPlot(double x_min, double x_max, double y_min, double y_max, int width_px = 640);

  void SetTitle(const std::string& title) { title_ = title; }
  // e.g. "x (m)", "y (m)": axes are labelled with their units.
  void SetAxisLabels(const std::string& x_label, const std::string& y_label);

  // Rings: the first is outer, the rest holes (filled with the even-odd rule).
  void Polygon(const std::vector<std::vector<Eigen::Vector2d>>& rings, const SvgStyle& style);
  void Polyline(const std::vector<Eigen::Vector2d>& points, const SvgStyle& style, bool closed = false);
  // A marker of `size_px`, with a tooltip `title` (may be empty).
  void Marker(const Eigen::Vector2d& at, SvgMarker shape, double size_px, const SvgStyle& style,
              const std::string& title = "");
  // An arrow from `from` to `to` (data coordinates), head of `head_px`.
  void Arrow(const Eigen::Vector2d& from, const Eigen::Vector2d& to, const SvgStyle& style, double head_px = 5);
  void Text(const Eigen::Vector2d& at, const std::string& text, const std::string& color = "#1f2328",
            int size_px = 11);
  // Legend entries, drawn in the top-right corner outside the plot area.
  void LegendLine(const std::string& label, const SvgStyle& style);
  void LegendMarker(const std::string& label, SvgMarker shape, const SvgStyle& style);

  std::string ToString() const;

  // Pixel coordinates of a data point (for tests).
  Eigen::Vector2d ToPixel(const Eigen::Vector2d& p) const;

 private:
  struct LegendEntry {
    std::string label;
    SvgStyle style;
    bool marker = false;
    SvgMarker shape = SvgMarker::kCircle;
  };
  std::string MarkerPath(const Eigen::Vector2d& px, SvgMarker shape, double size) const;

  double x0_, x1_, y0_, y1_;
  double scale_;          // pixels per data unit
  double plot_w_, plot_h_;
  double left_ = 64, top_ = 36, right_ = 190, bottom_ = 48;
  std::string title_, x_label_, y_label_;
  std::vector<std::string> elements_;
  std::vector<LegendEntry> legend_;
};

// "Nice" tick positions covering [lo, hi] (steps 1, 2 or 5 times a power of ten).
std::vector<double> NiceTicks(double lo, double hi, int target_count = 6);

}  // namespace diffeocert::reports
