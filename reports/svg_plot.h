// A small SVG plotter for self-contained figures (no scripts, no CSS needed,
// no external fonts): linear axes with "nice" ticks and labels with units,
// optional equal aspect (maps), polylines, filled rings, markers, circles,
// raster cells, text, a colour bar and a legend below the plot. Used by the
// certificate's figures (reports/figures.h) and the planner's --svg.
//
//   svg::PlotOptions o;
//   o.title = "World";
//   o.equal_aspect = true;
//   svg::Plot plot({"x (m)", -8, 8}, {"y (m)", -8, 8}, o);
//   svg::Style path;
//   path.stroke = "#0969da";
//   plot.Polyline(points, path, "trajectory");
//   plot.LegendLine("trajectory to the goal", path);
//   std::string text = plot.Render();  // "<svg ...>...</svg>"
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace diffeocert::reports::svg {

using Point = std::array<double, 2>;

struct Style {
  std::string stroke = "none";
  std::string fill = "none";
  double stroke_width = 1.5;
  std::string dash;  // stroke-dasharray, e.g. "6 3"
  double fill_opacity = 1.0;
  double stroke_opacity = 1.0;
};

enum class Shape { kCircle, kCross, kStar, kSquare, kDiamond, kTriangle };

struct Axis {
  std::string label;  // with its unit: "x (m)", "arc length (m)"
  double lo = 0;
  double hi = 1;
};

struct PlotOptions {
  double width = 680;        // pixels, the whole figure
  double plot_height = 420;  // pixels of the plot area (equal aspect: at most this)
  std::string title;
  bool equal_aspect = false;  // one data unit is as long on both axes (ranges are widened to fit)
  std::string id = "plot";    // unique within a page: prefixes the clip path's id
  std::string aria_label;     // defaults to the title
  double right_margin = 20;   // pixels right of the plot area (96 leaves room for a colour bar)
};

class Plot {
 public:
  Plot(Axis x, Axis y, PlotOptions options);

  // Data coordinates -> pixels.
  double X(double x) const;
  double Y(double y) const;
  const Axis& x_axis() const { return x_; }
  const Axis& y_axis() const { return y_; }

  // Data elements, clipped to the plot area; `css_class` tags the element for tests and styling.
  void Polyline(const std::vector<Point>& points, const Style& style, const std::string& css_class = "");
  // Rings as one path (fill-rule evenodd: holes stay open).
  void Rings(const std::vector<std::vector<Point>>& rings, const Style& style, const std::string& css_class = "");
  void Marker(const Point& at, Shape shape, double size_px, const Style& style, const std::string& css_class = "");
  // A circle of `radius` data units (an ellipse unless the aspect is equal).
  void Circle(const Point& center, double radius, const Style& style, const std::string& css_class = "");
  // Axis-aligned cells [x0, x1] x [y0, y1] in data units, each with its own fill;
  // drawn at least `min_px` pixels wide and high (centred), so thin features stay visible.
  void Cell(double x0, double y0, double x1, double y1, const std::string& fill, const std::string& css_class = "",
            double min_px = 0);
  void HorizontalLine(double y, const Style& style, const std::string& label = "", const std::string& css_class = "");
  void VerticalLine(double x, const Style& style, const std::string& label = "", const std::string& css_class = "");
  // Text next to a data point (placed right of it, or left when it would leave the
  // plot), above it, or below it with `below` (two labels at nearby points).
  void Label(const Point& at, const std::string& text, const std::string& color = "#1f2328", bool below = false);

  // Legend entries, drawn in rows below the plot.
  void LegendLine(const std::string& label, const Style& style);
  void LegendPatch(const std::string& label, const Style& style);
  void LegendMarker(const std::string& label, Shape shape, const Style& style);

  // A vertical colour bar right of the plot (set PlotOptions::right_margin = 96):
  // `stops` evenly spaced from lo to hi, tick labels given by the caller (value, text).
  void ColorBar(const std::vector<std::string>& stops, double lo, double hi,
                const std::vector<std::pair<double, std::string>>& ticks, const std::string& label);

  std::string Render() const;

  // Ticks at 1, 2, 2.5 or 5 times a power of ten, about `target` of them in [lo, hi].
  static std::vector<double> NiceTicks(double lo, double hi, int target = 6);
  // A tick label with as many decimals as the step needs ("0.25", "-4", "1e+04").
  static std::string TickLabel(double value, double step);

 private:
  enum class LegendKind { kLine, kPatch, kMarker };
  struct LegendEntry {
    std::string label;
    Style style;
    LegendKind kind;
    Shape shape;
  };
  std::string MarkerSvg(double px, double py, Shape shape, double size, const Style& style,
                        const std::string& css_class) const;

  Axis x_, y_;
  PlotOptions options_;
  double left_ = 72, right_ = 20, top_ = 34, plot_w_ = 0, plot_h_ = 0;
  std::string body_;     // clipped data elements
  std::string overlay_;  // labels (not clipped)
  std::vector<LegendEntry> legend_;
  struct ColorBarSpec {
    std::vector<std::string> stops;
    double lo, hi;
    std::vector<std::pair<double, std::string>> ticks;
    std::string label;
  };
  std::optional<ColorBarSpec> colorbar_;
};

// Colour of t in [0, 1] on a perceptually ordered dark-blue -> yellow scale.
std::string SequentialColor(double t);

}  // namespace diffeocert::reports::svg
